// The one list of built-in catalog entries: a new backbone or context module is a file of its own
// (models/backbones/, models/query/) and one line here.
#include "models/builtins/builtins.h"

#include "models/backbones/backbones.h"
#include "models/query/context_modules.h"

namespace nco::model {

void register_builtins() {
  static const bool registered = [] {
    register_cada_backbone();
    register_mtpomo_backbone();
    register_mvmoe_backbone();
    register_mvmoe_light_backbone();
    register_pomo_backbone();
    register_reld_backbone();
    register_routefinder_backbone();

    register_concat_context();  // with the presets pre, fge
    register_carm_context();    // carm, pre_carm
    register_pre_linear_context();
    register_post_linear_context();
    return true;
  }();
  (void)registered;
}

}  // namespace nco::model
