#include "envs/env.h"

#include "core/error.h"
#include "core/strings.h"
#include "envs/env_state.h"

namespace nco {

int64_t context_width(ContextLayout layout) {
  switch (layout) {
    case ContextLayout::Mvmoe: return 4;
    case ContextLayout::RouteFinder: return 3;
    case ContextLayout::Cada: return 5;
    case ContextLayout::RouteFinderBaseline: return 4;
  }
  return 0;
}

void record_action(EnvState& s, const torch::Tensor& action) {
  if (!s.action_buffer.defined() || s.steps == s.action_buffer.size(2)) {
    const int64_t capacity = s.action_buffer.defined() ? 2 * s.action_buffer.size(2) : 2 * s.N1 + 2;
    auto grown = torch::zeros({s.B, s.P, capacity}, torch::kLong);
    if (s.action_buffer.defined()) grown.slice(2, 0, s.steps).copy_(s.action_buffer.slice(2, 0, s.steps));
    s.action_buffer = grown;
  }
  s.action_buffer.select(2, s.steps).copy_(action);
  ++s.steps;
}

Env::Env(Instance instance, EnvOptions options) : state_(std::make_unique<EnvState>()) {
  EnvState& s = *state_;
  s.instance = std::move(instance);
  s.options = options;
  s.B = s.instance.batch();
  s.N1 = s.instance.size() + 1;
  const auto& locs = s.instance.locs;
  if (locs.dim() != 3 || locs.size(2) != 2 || s.N1 < 2) throw Error("env: instance locations must be [B, N+1, 2] with N >= 1");
  // Computed once per batch with the official expression, so every mask comparison sees the
  // same float32 distances as the reference implementations.
  s.dist = (locs.unsqueeze(2) - locs.unsqueeze(1)).norm(2, -1);
  s.depot_dist = s.dist.slice(1, 0, 1);
  s.closed = (~s.instance.open).to(torch::kFloat32).view({s.B, 1, 1});
  rules_ = s.instance.protocol == Protocol::Mvmoe ? make_mvmoe_rules() : make_routefinder_rules();
  rules_->choose_starts(s);
  reset();
}

Env::Env(std::unique_ptr<EnvState> state, std::unique_ptr<ProtocolRules> rules)
    : state_(std::move(state)), rules_(std::move(rules)) {}

Env Env::gather_trajectories(const at::Tensor& index) const {
  const EnvState& s = *state_;
  if (index.dim() != 2 || index.size(0) != s.B || index.size(1) < 1 || index.scalar_type() != torch::kLong) {
    throw Error("env: gather_trajectories() needs a [" + std::to_string(s.B) + ", P'] int64 index");
  }
  if (index.numel() > 0 && (index.min().item<int64_t>() < 0 || index.max().item<int64_t>() >= s.P)) {
    throw Error("env: gather_trajectories(): an index is outside the " + std::to_string(s.P) + " trajectories");
  }
  auto g = std::make_unique<EnvState>();
  g->instance = s.instance;
  g->options = s.options;
  g->B = s.B;
  g->P = index.size(1);
  g->N1 = s.N1;
  g->dist = s.dist;
  g->depot_dist = s.depot_dist;
  g->closed = s.closed;
  auto rows = [&](const torch::Tensor& t) { return t.defined() ? EnvState::trajectories(t, index) : t; };
  g->start_nodes = rows(s.start_nodes);
  g->current = rows(s.current);
  g->length = rows(s.length);
  g->time = rows(s.time);
  g->visited = rows(s.visited);
  g->finished = rows(s.finished);
  g->feasible = rows(s.feasible);
  g->unvisited = rows(s.unvisited);
  g->action_buffer = rows(s.action_buffer);
  g->steps = s.steps;
  return Env(std::move(g), rules_->gathered(index));
}

Env::~Env() = default;
Env::Env(Env&&) noexcept = default;
Env& Env::operator=(Env&&) noexcept = default;

const Instance& Env::instance() const { return state_->instance; }
int64_t Env::batch() const { return state_->B; }
int64_t Env::pomo() const { return state_->P; }
int64_t Env::nodes() const { return state_->N1; }
int64_t Env::steps() const { return state_->steps; }

void Env::reset() {
  EnvState& s = *state_;
  s.steps = 0;
  s.current = torch::zeros({s.B, s.P}, torch::kLong);
  s.length = torch::zeros({s.B, s.P});
  s.time = torch::zeros({s.B, s.P});
  s.visited = torch::zeros({s.B, s.P, s.N1}, torch::kBool);
  s.finished = torch::zeros({s.B, s.P}, torch::kBool);
  rules_->reset(s);
}

const at::Tensor& Env::start_nodes() const {
  if (!state_->start_nodes.defined()) throw Error("env: start_nodes() needs EnvOptions::multi_start");
  return state_->start_nodes;
}

void Env::step(const at::Tensor& action) {
  EnvState& s = *state_;
  if (action.sizes() != at::IntArrayRef{s.B, s.P} || action.scalar_type() != torch::kLong) {
    throw Error("env: step() needs a [" + std::to_string(s.B) + ", " + std::to_string(s.P) + "] int64 action");
  }
  rules_->step(s, action);
}

bool Env::done() const { return state_->finished.all().item<bool>(); }

const at::Tensor& Env::feasible() const { return state_->feasible; }
const at::Tensor& Env::unvisited() const { return state_->unvisited; }
const at::Tensor& Env::finished() const { return state_->finished; }
const at::Tensor& Env::current_node() const { return state_->current; }

at::Tensor Env::context(ContextLayout layout) const { return rules_->context(*state_, layout); }

at::Tensor Env::actions() const { return state_->action_buffer.slice(2, 0, state_->steps); }

at::Tensor Env::cost() const {
  const EnvState& s = *state_;
  const auto acts = actions();
  const int64_t t = acts.size(2);
  // The official reward: gather the visited coordinates, pair each with the next one cyclically,
  // sqrt of the summed squares (not torch.norm: the two differ in the last bit).
  const auto xy = s.instance.locs.gather(1, acts.reshape({s.B, s.P * t, 1}).expand({s.B, s.P * t, 2})).view({s.B, s.P, t, 2});
  const auto next = acts.roll(-1, 2);
  auto segments = (xy - xy.roll(-1, 2)).pow(2).sum(3).sqrt();
  if (s.options.cost_rounding_scale > 0) {
    segments = torch::round(segments * s.options.cost_rounding_scale) / s.options.cost_rounding_scale;
  }
  // Open routes do not pay for legs into the depot.
  segments = segments.masked_fill(s.instance.open.view({s.B, 1, 1}) & (next == 0), 0.0);
  return segments.sum(2);
}

at::Tensor Env::reward() const { return -cost(); }

std::vector<MaskTerm> Env::explain() const { return rules_->explain(*state_); }

std::vector<std::pair<std::string, at::Tensor>> Env::state_variables() const {
  std::vector<std::pair<std::string, at::Tensor>> out{
      {"current_node", state_->current}, {"current_time", state_->time}, {"route_length", state_->length}};
  rules_->append_counters(out);
  return out;
}

void check_servable(const Instance& instance) {
  EnvOptions options;
  options.multi_start = false;
  options.pomo_size = 1;
  const Env env(instance, options);
  const auto terms = env.rules_->unservable(*env.state_);
  auto blocked = torch::zeros({env.batch(), env.nodes()}, torch::kBool);
  for (const auto& t : terms) blocked |= t.blocked.squeeze(1);
  blocked.select(1, 0).fill_(false);  // the depot is not a customer
  if (!blocked.any().item<bool>()) return;
  const auto where = blocked.nonzero();
  const int64_t b = where[0][0].item<int64_t>(), j = where[0][1].item<int64_t>();
  std::vector<std::string> reasons;
  for (const auto& t : terms) {
    if (t.blocked[b][0][j].item<bool>()) {
      std::string r = t.rule;
      if (t.excess.defined()) r += " (exceeded by " + format_double(t.excess[b][0][j].item<double>()) + ")";
      reasons.push_back(r);
    }
  }
  throw DataError(instance.source + ": instance " + std::to_string(b) + ": customer " + std::to_string(j) +
                  " cannot be served by any route: " + join(reasons, ", ") +
                  " (" + std::to_string(blocked.sum().item<int64_t>()) + " such customers in the batch)");
}

}  // namespace nco
