// A Python pickle reader (protocols 0-5, the opcodes that plain data, numpy scalars and torch
// archives use) and a small writer. The reader builds an immutable value tree; nothing is
// executed: a class reference (GLOBAL) is recorded by name and a call (REDUCE/NEWOBJ) is kept
// as an Object node with its callable and arguments, for the format layers to interpret.
//
// Values live in an arena owned by the Document, so cyclic or very deep structures that a
// corrupt file may build are harmless (no recursive destruction, no reference cycles).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace nco::io::pickle {

enum class Kind { None, Bool, Int, Float, Str, Bytes, List, Tuple, Dict, Set, Global, Object, PersistentId };

const char* kind_name(Kind kind);

struct Value {
  Kind kind = Kind::None;
  bool boolean = false;
  int64_t integer = 0;
  double number = 0.0;
  std::string text;                                             ///< Str, Bytes; Global: module
  std::string name;                                             ///< Global: attribute name
  std::vector<const Value*> items;                              ///< List, Tuple, Set; Object: call arguments
  std::vector<std::pair<const Value*, const Value*>> entries;   ///< Dict; Object: items set on it (OrderedDict)
  const Value* callable = nullptr;                              ///< Object: what REDUCE/NEWOBJ called
  const Value* state = nullptr;                                 ///< Object: BUILD state
  const Value* pid = nullptr;                                   ///< PersistentId: the id

  bool is(Kind k) const { return kind == k; }
  /// Float, Int or Bool as a double; nullopt-like failure is signalled by the bool.
  bool to_double(double& out) const;
  /// For Global: "module.name".
  std::string qualified_name() const { return text + "." + name; }
  /// Whether this is an Object made by calling the global `module.name`.
  bool is_call_of(std::string_view module, std::string_view name) const;
  /// Dict or Object-with-items lookup by string key; nullptr if absent.
  const Value* find(std::string_view key) const;
};

class Document {
 public:
  /// Parses a whole pickle. `context` (the file name) prefixes every error. Throws DataError.
  static Document parse(std::string_view bytes, std::string context);

  const Value& root() const { return *root_; }
  const std::string& context() const { return context_; }

 private:
  std::vector<std::unique_ptr<Value>> arena_;
  const Value* root_ = nullptr;
  std::string context_;
  friend class Parser;
};

/// Short description of a value for error messages ("a list of 3", "a float 0.5", ...).
std::string describe(const Value& v);

// Typed access for the format layers; `where` names the place in errors
// ("f.pkl: record 3, demand"). Each throws DataError on a mismatch.

/// Items of a list or tuple.
const std::vector<const Value*>& sequence(const Value& v, const std::string& where);
/// Items of a list or tuple that must have exactly `n` of them.
const std::vector<const Value*>& sequence(const Value& v, std::size_t n, const std::string& where);
/// A Python int/float/bool or a numpy scalar (numpy.core.multiarray.scalar of a numeric dtype).
double number(const Value& v, const std::string& where);
/// A Python int or an integer-valued numpy scalar.
int64_t integer(const Value& v, const std::string& where);

/// Streaming writer of protocol-4 pickles that Python's `pickle.load` reads. The caller emits
/// opcodes in stack order (as the pickle virtual machine consumes them).
class Writer {
 public:
  Writer();  ///< emits PROTO 4

  Writer& none();
  Writer& boolean(bool v);
  Writer& integer(int64_t v);
  Writer& number(double v);
  Writer& str(std::string_view v);
  Writer& bytes(std::string_view v);
  Writer& mark();
  Writer& empty_list();
  Writer& appends();          ///< appends everything since the mark to the list below it
  Writer& tuple();            ///< tuple of everything since the mark
  Writer& empty_tuple();
  Writer& empty_dict();
  Writer& setitems();         ///< key/value pairs since the mark into the dict (or object) below it
  Writer& global(std::string_view module, std::string_view name);
  Writer& reduce();           ///< callable, args-tuple -> object
  Writer& build();            ///< object, state -> object with state
  Writer& persistent_id();    ///< pid value -> persistent object reference
  /// Emits STOP and returns the finished bytes.
  std::string finish();

  /// Convenience: a list of floats as one value.
  Writer& float_list(const double* values, std::size_t n);

 private:
  std::string out_;
};

}  // namespace nco::io::pickle
