#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "core/error.h"
#include "core/strings.h"
#include "io/binary.h"
#include "io/pickle.h"

namespace nco::io::pickle {

const char* kind_name(Kind kind) {
  switch (kind) {
    case Kind::None: return "None";
    case Kind::Bool: return "bool";
    case Kind::Int: return "int";
    case Kind::Float: return "float";
    case Kind::Str: return "str";
    case Kind::Bytes: return "bytes";
    case Kind::List: return "list";
    case Kind::Tuple: return "tuple";
    case Kind::Dict: return "dict";
    case Kind::Set: return "set";
    case Kind::Global: return "global";
    case Kind::Object: return "object";
    case Kind::PersistentId: return "persistent id";
  }
  return "?";
}

bool Value::to_double(double& out) const {
  switch (kind) {
    case Kind::Float: out = number; return true;
    case Kind::Int: out = static_cast<double>(integer); return true;
    case Kind::Bool: out = boolean ? 1.0 : 0.0; return true;
    default: return false;
  }
}

bool Value::is_call_of(std::string_view module, std::string_view attr) const {
  return kind == Kind::Object && callable && callable->kind == Kind::Global && callable->text == module &&
         callable->name == attr;
}

const Value* Value::find(std::string_view key) const {
  for (const auto& [k, v] : entries) {
    if (k->kind == Kind::Str && k->text == key) return v;
  }
  return nullptr;
}

std::string describe(const Value& v) {
  switch (v.kind) {
    case Kind::Float: return "a float " + format_double(v.number);
    case Kind::Int: return "an int " + std::to_string(v.integer);
    case Kind::Str: return "a str '" + v.text.substr(0, 40) + "'";
    case Kind::List: return "a list of " + std::to_string(v.items.size());
    case Kind::Tuple: return "a tuple of " + std::to_string(v.items.size());
    case Kind::Dict: return "a dict of " + std::to_string(v.entries.size());
    case Kind::Global: return "the global " + v.qualified_name();
    case Kind::Object:
      return v.callable && v.callable->kind == Kind::Global ? "an object " + v.callable->qualified_name() : "an object";
    default: return std::string("a ") + kind_name(v.kind);
  }
}

const std::vector<const Value*>& sequence(const Value& v, const std::string& where) {
  if (v.kind != Kind::List && v.kind != Kind::Tuple) throw DataError(where + ": expected a list, got " + describe(v));
  return v.items;
}

const std::vector<const Value*>& sequence(const Value& v, std::size_t n, const std::string& where) {
  const auto& items = sequence(v, where);
  if (items.size() != n) {
    throw DataError(where + ": expected " + std::to_string(n) + " entries, got " + std::to_string(items.size()));
  }
  return items;
}

namespace {

// Protocol-2 pickles carry bytes as _codecs.encode(<latin-1 text as str>, 'latin1').
bool latin1_bytes(const Value& v, std::string& out) {
  if (v.kind == Kind::Bytes) {
    out = v.text;
    return true;
  }
  if (!v.is_call_of("_codecs", "encode") || v.items.size() != 2 || v.items[0]->kind != Kind::Str) return false;
  out.clear();
  const std::string& utf8 = v.items[0]->text;
  for (std::size_t i = 0; i < utf8.size(); ++i) {
    const auto c = static_cast<unsigned char>(utf8[i]);
    if (c < 0x80) {
      out += static_cast<char>(c);
    } else if ((c & 0xe0) == 0xc0 && c <= 0xc3 && i + 1 < utf8.size()) {  // U+0080..U+00FF
      out += static_cast<char>(((c & 0x1f) << 6) | (static_cast<unsigned char>(utf8[++i]) & 0x3f));
    } else {
      return false;
    }
  }
  return true;
}

// numpy pickles a scalar as scalar(dtype(code, False, True) + BUILD state (3, order, ...), raw bytes).
bool numpy_scalar(const Value& v, double& out, bool& integral) {
  const bool is_scalar = v.is_call_of("numpy.core.multiarray", "scalar") || v.is_call_of("numpy._core.multiarray", "scalar");
  if (!is_scalar || v.items.size() != 2) return false;
  const Value* dtype = v.items[0];
  const Value* raw = v.items[1];
  std::string bytes;
  if (!dtype || !dtype->is_call_of("numpy", "dtype") || dtype->items.empty() || dtype->items[0]->kind != Kind::Str ||
      !latin1_bytes(*raw, bytes)) {
    return false;
  }
  const std::string& code = dtype->items[0]->text;
  char order = '<';
  if (dtype->state && dtype->state->kind == Kind::Tuple && dtype->state->items.size() > 1 &&
      dtype->state->items[1]->kind == Kind::Str && !dtype->state->items[1]->text.empty()) {
    order = dtype->state->items[1]->text[0];
  }
  if (order == '>') std::reverse(bytes.begin(), bytes.end());
  auto load = [&bytes](auto zero) {
    decltype(zero) x;
    std::memcpy(&x, bytes.data(), sizeof x);
    return x;
  };
  const std::size_t n = bytes.size();
  integral = code[0] == 'i' || code[0] == 'u' || code[0] == 'b';
  if (code == "f8" && n == 8) out = load(double{});
  else if (code == "f4" && n == 4) out = load(float{});
  else if (code == "i8" && n == 8) out = static_cast<double>(load(int64_t{}));
  else if (code == "i4" && n == 4) out = load(int32_t{});
  else if (code == "u8" && n == 8) out = static_cast<double>(load(uint64_t{}));
  else if (code == "u4" && n == 4) out = load(uint32_t{});
  else if (code == "b1" && n == 1) out = bytes[0] != 0;
  else return false;
  return true;
}

}  // namespace

double number(const Value& v, const std::string& where) {
  double out = 0;
  bool integral = false;
  if (v.to_double(out) || numpy_scalar(v, out, integral)) return out;
  throw DataError(where + ": expected a number, got " + describe(v));
}

int64_t integer(const Value& v, const std::string& where) {
  if (v.kind == Kind::Int) return v.integer;
  double out = 0;
  bool integral = false;
  if (numpy_scalar(v, out, integral) && integral) return static_cast<int64_t>(out);
  throw DataError(where + ": expected an integer, got " + describe(v));
}

// The pickle virtual machine, restricted to building data (nothing is ever called).
class Parser {
 public:
  Parser(std::string_view bytes, Document& doc) : in_(bytes, doc.context_), doc_(doc) {}

  const Value* run() {
    while (true) {
      if (in_.at_end()) in_.fail("truncated: the pickle ends before its STOP opcode");
      const std::size_t op_offset = in_.offset();
      const uint8_t op = in_.u8();
      if (op == '.') break;  // STOP
      dispatch(op, op_offset);
    }
    if (stack_.size() != 1 || !marks_.empty()) {
      in_.fail("malformed pickle: " + std::to_string(stack_.size()) + " values left on the stack at STOP");
    }
    return stack_.back();
  }

 private:
  Value* make(Kind kind) {
    doc_.arena_.push_back(std::make_unique<Value>());
    Value* v = doc_.arena_.back().get();
    v->kind = kind;
    return v;
  }

  void push(Value* v) {
    if (stack_.size() >= kMaxStack) in_.fail("malformed pickle: stack deeper than " + std::to_string(kMaxStack));
    stack_.push_back(v);
  }

  Value* pop() {
    if (stack_.size() <= stack_floor()) in_.fail("malformed pickle: stack underflow");
    Value* v = stack_.back();
    stack_.pop_back();
    return v;
  }

  Value* top() {
    if (stack_.size() <= stack_floor()) in_.fail("malformed pickle: stack underflow");
    return stack_.back();
  }

  std::size_t stack_floor() const { return marks_.empty() ? 0 : marks_.back(); }

  // Everything above the topmost mark; removes it and the mark.
  std::vector<Value*> pop_mark() {
    if (marks_.empty()) in_.fail("malformed pickle: no MARK on the stack");
    const std::size_t m = marks_.back();
    marks_.pop_back();
    std::vector<Value*> items(stack_.begin() + static_cast<std::ptrdiff_t>(m), stack_.end());
    stack_.resize(m);
    return items;
  }

  void memo_put(uint64_t key) {
    if (stack_.empty()) in_.fail("malformed pickle: memoize with an empty stack");
    memo_[key] = stack_.back();
  }

  void memo_get(uint64_t key) {
    const auto it = memo_.find(key);
    if (it == memo_.end()) in_.fail("malformed pickle: memo entry " + std::to_string(key) + " was never stored");
    push(it->second);
  }

  Value* make_int(int64_t v) {
    Value* x = make(Kind::Int);
    x->integer = v;
    return x;
  }

  Value* make_text(Kind kind, std::string_view s) {
    Value* x = make(kind);
    x->text.assign(s.data(), s.size());
    return x;
  }

  std::string_view sized(uint64_t n) {
    if (n > in_.remaining()) in_.fail("truncated: a string of " + std::to_string(n) + " bytes does not fit");
    return in_.bytes(static_cast<std::size_t>(n));
  }

  void append_to(Value* container, const std::vector<Value*>& items) {
    if (container->kind != Kind::List && container->kind != Kind::Object) {
      in_.fail(std::string("malformed pickle: APPEND to a ") + kind_name(container->kind));
    }
    container->items.insert(container->items.end(), items.begin(), items.end());
  }

  void set_items(Value* container, const std::vector<Value*>& kv) {
    if (container->kind != Kind::Dict && container->kind != Kind::Object) {
      in_.fail(std::string("malformed pickle: SETITEM on a ") + kind_name(container->kind));
    }
    if (kv.size() % 2) in_.fail("malformed pickle: SETITEMS with an odd number of values");
    for (std::size_t i = 0; i < kv.size(); i += 2) container->entries.emplace_back(kv[i], kv[i + 1]);
  }

  Value* make_global(std::string module, std::string name) {
    Value* g = make(Kind::Global);
    g->text = std::move(module);
    g->name = std::move(name);
    return g;
  }

  Value* make_object(Value* callable, Value* args) {
    if (args->kind != Kind::Tuple) in_.fail("malformed pickle: call arguments are not a tuple");
    Value* obj = make(Kind::Object);
    obj->callable = callable;
    obj->items = args->items;
    return obj;
  }

  int64_t text_int(std::string_view line) {
    std::string_view s = trim(line);
    if (!s.empty() && s.back() == 'L') s.remove_suffix(1);
    const auto v = parse_int(s);
    if (!v) in_.fail("malformed pickle: bad integer literal '" + std::string(s) + "'");
    return *v;
  }

  void dispatch(uint8_t op, std::size_t op_offset) {
    switch (op) {
      case 0x80: {  // PROTO
        const uint8_t version = in_.u8();
        if (version > 5) in_.fail("unsupported pickle protocol " + std::to_string(version));
        break;
      }
      case 0x95: in_.le64(); break;  // FRAME: framing is only a read-ahead hint
      case '(': marks_.push_back(stack_.size()); break;
      case '0': pop(); break;
      case '1': pop_mark(); break;
      case '2': push(top()); break;
      case 'N': push(make(Kind::None)); break;
      case 0x88:
      case 0x89: {
        Value* b = make(Kind::Bool);
        b->boolean = op == 0x88;
        push(b);
        break;
      }
      case 'J': push(make_int(in_.le_signed(4))); break;
      case 'K': push(make_int(in_.u8())); break;
      case 'M': push(make_int(in_.le16())); break;
      case 0x8a: push(make_int(in_.le_signed(in_.u8()))); break;
      case 0x8b: {
        const uint32_t n = in_.le32();
        if (n > 8) in_.fail("integer of " + std::to_string(n) + " bytes does not fit in 64 bits");
        push(make_int(in_.le_signed(n)));
        break;
      }
      case 'I': {
        const std::string_view line = in_.line();
        if (line == "01" || line == "00") {  // protocol-0 booleans
          Value* b = make(Kind::Bool);
          b->boolean = line == "01";
          push(b);
        } else {
          push(make_int(text_int(line)));
        }
        break;
      }
      case 'L': push(make_int(text_int(in_.line()))); break;
      case 'G': {
        Value* f = make(Kind::Float);
        f->number = in_.be_f64();
        push(f);
        break;
      }
      case 'F': {
        const auto v = parse_double(in_.line());
        if (!v) in_.fail("malformed pickle: bad float literal");
        Value* f = make(Kind::Float);
        f->number = *v;
        push(f);
        break;
      }
      case 0x8c: push(make_text(Kind::Str, sized(in_.u8()))); break;
      case 'X': push(make_text(Kind::Str, sized(in_.le32()))); break;
      case 0x8d: push(make_text(Kind::Str, sized(in_.le64()))); break;
      case 'U': push(make_text(Kind::Str, sized(in_.u8()))); break;  // py2 SHORT_BINSTRING
      case 'T': push(make_text(Kind::Str, sized(in_.le32()))); break;
      case 'C': push(make_text(Kind::Bytes, sized(in_.u8()))); break;
      case 'B': push(make_text(Kind::Bytes, sized(in_.le32()))); break;
      case 0x8e: push(make_text(Kind::Bytes, sized(in_.le64()))); break;
      case 0x96: push(make_text(Kind::Bytes, sized(in_.le64()))); break;  // BYTEARRAY8
      case ']': push(make(Kind::List)); break;
      case 'l': {
        Value* list = make(Kind::List);
        for (Value* v : pop_mark()) list->items.push_back(v);
        push(list);
        break;
      }
      case 'a': {
        Value* v = pop();
        append_to(top(), {v});
        break;
      }
      case 'e': {
        std::vector<Value*> items = pop_mark();
        append_to(top(), items);
        break;
      }
      case ')': push(make(Kind::Tuple)); break;
      case 't':
      case 0x85:
      case 0x86:
      case 0x87: {
        std::vector<Value*> items;
        if (op == 't') {
          items = pop_mark();
        } else {
          const int n = op - 0x84;
          for (int i = 0; i < n; ++i) items.insert(items.begin(), pop());
        }
        Value* t = make(Kind::Tuple);
        t->items.assign(items.begin(), items.end());
        push(t);
        break;
      }
      case '}': push(make(Kind::Dict)); break;
      case 'd': {
        Value* d = make(Kind::Dict);
        set_items(d, pop_mark());
        push(d);
        break;
      }
      case 's': {
        Value* v = pop();
        Value* k = pop();
        set_items(top(), {k, v});
        break;
      }
      case 'u': {
        std::vector<Value*> kv = pop_mark();
        set_items(top(), kv);
        break;
      }
      case 0x8f: push(make(Kind::Set)); break;
      case 0x90: {
        std::vector<Value*> items = pop_mark();
        Value* s = top();
        if (s->kind != Kind::Set) in_.fail("malformed pickle: ADDITEMS on a non-set");
        s->items.insert(s->items.end(), items.begin(), items.end());
        break;
      }
      case 0x91: {
        Value* s = make(Kind::Set);
        for (Value* v : pop_mark()) s->items.push_back(v);
        push(s);
        break;
      }
      case 'c': {
        std::string module(in_.line());
        std::string name(in_.line());
        push(make_global(std::move(module), std::move(name)));
        break;
      }
      case 0x93: {
        Value* name = pop();
        Value* module = pop();
        if (module->kind != Kind::Str || name->kind != Kind::Str) in_.fail("malformed pickle: STACK_GLOBAL needs two strings");
        push(make_global(module->text, name->text));
        break;
      }
      case 'R': {
        Value* args = pop();
        Value* callable = pop();
        push(make_object(callable, args));
        break;
      }
      case 0x81: {  // NEWOBJ: cls.__new__(cls, *args)
        Value* args = pop();
        Value* cls = pop();
        push(make_object(cls, args));
        break;
      }
      case 0x92: {  // NEWOBJ_EX: keyword arguments are kept as the state
        Value* kwargs = pop();
        Value* args = pop();
        Value* cls = pop();
        Value* obj = make_object(cls, args);
        obj->state = kwargs;
        push(obj);
        break;
      }
      case 'b': {
        Value* state = pop();
        Value* obj = top();
        if (obj->kind != Kind::Object) in_.fail(std::string("malformed pickle: BUILD on a ") + kind_name(obj->kind));
        obj->state = state;
        break;
      }
      case 'Q': {
        Value* ref = make(Kind::PersistentId);
        ref->pid = pop();
        push(ref);
        break;
      }
      case 'P': {
        Value* ref = make(Kind::PersistentId);
        ref->pid = make_text(Kind::Str, in_.line());
        push(ref);
        break;
      }
      case 'q': memo_put(in_.u8()); break;
      case 'r': memo_put(in_.le32()); break;
      case 0x94: memo_put(memo_.size()); break;
      case 'p': memo_put(static_cast<uint64_t>(text_int(in_.line()))); break;
      case 'h': memo_get(in_.u8()); break;
      case 'j': memo_get(in_.le32()); break;
      case 'g': memo_get(static_cast<uint64_t>(text_int(in_.line()))); break;
      default: {
        in_.seek(op_offset);
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02x", op);
        in_.fail(std::string("unsupported or corrupt pickle opcode ") + hex);
      }
    }
  }

  static constexpr std::size_t kMaxStack = 1 << 20;

  ByteReader in_;
  Document& doc_;
  std::vector<Value*> stack_;
  std::vector<std::size_t> marks_;
  std::unordered_map<uint64_t, Value*> memo_;
};

Document Document::parse(std::string_view bytes, std::string context) {
  Document doc;
  doc.context_ = std::move(context);
  Parser parser(bytes, doc);
  doc.root_ = parser.run();
  return doc;
}

}  // namespace nco::io::pickle
