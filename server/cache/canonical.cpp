#include "server/cache/canonical.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <map>

#include "server/cache/sha256.h"

namespace weft::server {

struct CanonicalEncoder::Node {
  char tag = 'r';
  int64_t i = 0;
  uint64_t u = 0;
  double d = 0.0;
  std::string s;
  // Record fields by name (std::map keeps bytewise order of std::string) or list elements.
  std::map<std::string, std::unique_ptr<Node>, std::less<>> fields;
  std::vector<std::unique_ptr<Node>> elements;
};

namespace {

constexpr char kHeader[] = "WEFTCANON1";

void PutU64(std::string& out, uint64_t v) {
  for (int shift = 56; shift >= 0; shift -= 8) out.push_back(static_cast<char>((v >> shift) & 0xff));
}

void PutString(std::string& out, std::string_view s) {
  PutU64(out, s.size());
  out.append(s.data(), s.size());
}

void Encode(const CanonicalEncoder::Node& n, std::string& out) {
  out.push_back(n.tag);
  switch (n.tag) {
    case 'i': PutU64(out, static_cast<uint64_t>(n.i)); break;
    case 'u': PutU64(out, n.u); break;
    case 'b': out.push_back(n.i ? 1 : 0); break;
    case 'd': PutU64(out, std::bit_cast<uint64_t>(n.d)); break;
    case 's': PutString(out, n.s); break;
    case 'r':
      PutU64(out, n.fields.size());
      for (const auto& [name, child] : n.fields) {
        PutString(out, name);
        Encode(*child, out);
      }
      break;
    case 'l':
      PutU64(out, n.elements.size());
      for (const auto& child : n.elements) Encode(*child, out);
      break;
  }
}

void Debug(const CanonicalEncoder::Node& n, int depth, std::string& out) {
  char buf[64];
  switch (n.tag) {
    case 'i': out += std::to_string(n.i); break;
    case 'u': out += std::to_string(n.u) + "u"; break;
    case 'b': out += n.i ? "true" : "false"; break;
    case 'd': std::snprintf(buf, sizeof buf, "%.17g", n.d); out += buf; break;
    case 's': out += '"' + n.s + '"'; break;
    case 'r':
      out += "{\n";
      for (const auto& [name, child] : n.fields) {
        out.append(2 * (depth + 1), ' ');
        out += name + ": ";
        Debug(*child, depth + 1, out);
        out += "\n";
      }
      out.append(2 * depth, ' ');
      out += "}";
      break;
    case 'l':
      out += "[\n";
      for (const auto& child : n.elements) {
        out.append(2 * (depth + 1), ' ');
        Debug(*child, depth + 1, out);
        out += "\n";
      }
      out.append(2 * depth, ' ');
      out += "]";
      break;
  }
}

}  // namespace

CanonicalEncoder::CanonicalEncoder(std::string_view model_version)
    : model_version_(model_version), root_(std::make_unique<Node>()) {
  stack_.push_back(root_.get());
  if (model_version_.empty()) error_ = InvalidArgument("model_version", "must not be empty");
}

CanonicalEncoder::~CanonicalEncoder() = default;
CanonicalEncoder::CanonicalEncoder(CanonicalEncoder&&) noexcept = default;
CanonicalEncoder& CanonicalEncoder::operator=(CanonicalEncoder&&) noexcept = default;

std::string CanonicalEncoder::PathOf(std::string_view name) const {
  std::string path;
  for (const auto& seg : path_) {
    if (!path.empty() && seg[0] != '[') path += '.';
    path += seg;
  }
  const Node* top = stack_.back();
  if (top->tag == 'l') {
    path += "[" + std::to_string(top->elements.size()) + "]";
  } else {
    if (!path.empty()) path += '.';
    path += name;
  }
  return path;
}

CanonicalEncoder::Node* CanonicalEncoder::Add(std::string_view name, char tag) {
  if (!error_.ok()) return nullptr;
  Node* top = stack_.back();
  auto node = std::make_unique<Node>();
  node->tag = tag;
  Node* raw = node.get();
  if (top->tag == 'l') {
    if (!name.empty()) {
      error_ = Internal("canonical encoder: list element " + PathOf(name) +
                        " must be unnamed, got name '" + std::string(name) + "'");
      return nullptr;
    }
    top->elements.push_back(std::move(node));
  } else {
    if (name.empty()) {
      error_ = Internal("canonical encoder: a field of record '" + PathOf("") + "' has no name");
      return nullptr;
    }
    auto [it, inserted] = top->fields.try_emplace(std::string(name), std::move(node));
    if (!inserted) {
      error_ = InvalidArgument(PathOf(name), "field set twice");
      return nullptr;
    }
  }
  return raw;
}

CanonicalEncoder& CanonicalEncoder::Int(std::string_view name, int64_t value) {
  if (Node* n = Add(name, 'i')) n->i = value;
  return *this;
}

CanonicalEncoder& CanonicalEncoder::Uint(std::string_view name, uint64_t value) {
  if (Node* n = Add(name, 'u')) n->u = value;
  return *this;
}

CanonicalEncoder& CanonicalEncoder::Bool(std::string_view name, bool value) {
  if (Node* n = Add(name, 'b')) n->i = value ? 1 : 0;
  return *this;
}

CanonicalEncoder& CanonicalEncoder::Double(std::string_view name, double value) {
  if (!error_.ok()) return *this;
  // Check before adding so the path names this field (a list index is the next element's).
  if (std::isnan(value)) {
    error_ = InvalidArgument(PathOf(name), "NaN is not a valid value");
    return *this;
  }
  if (value == 0.0 && std::signbit(value)) {
    error_ = InvalidArgument(PathOf(name), "-0.0 is not allowed (write 0)");
    return *this;
  }
  if (Node* n = Add(name, 'd')) n->d = value;
  return *this;
}

CanonicalEncoder& CanonicalEncoder::String(std::string_view name, std::string_view value) {
  if (Node* n = Add(name, 's')) n->s = std::string(value);
  return *this;
}

CanonicalEncoder& CanonicalEncoder::BeginRecord(std::string_view name) {
  if (!error_.ok()) return *this;
  const bool in_list = stack_.back()->tag == 'l';
  std::string seg = in_list ? "[" + std::to_string(stack_.back()->elements.size()) + "]" : std::string(name);
  if (Node* n = Add(name, 'r')) {
    stack_.push_back(n);
    path_.push_back(std::move(seg));
  }
  return *this;
}

CanonicalEncoder& CanonicalEncoder::BeginList(std::string_view name) {
  if (!error_.ok()) return *this;
  const bool in_list = stack_.back()->tag == 'l';
  std::string seg = in_list ? "[" + std::to_string(stack_.back()->elements.size()) + "]" : std::string(name);
  if (Node* n = Add(name, 'l')) {
    stack_.push_back(n);
    path_.push_back(std::move(seg));
  }
  return *this;
}

CanonicalEncoder& CanonicalEncoder::End() {
  if (!error_.ok()) return *this;
  if (stack_.size() <= 1) {
    error_ = Internal("canonical encoder: End() without an open record or list");
    return *this;
  }
  stack_.pop_back();
  path_.pop_back();
  return *this;
}

StatusOr<std::string> CanonicalEncoder::Finish() const {
  if (!error_.ok()) return error_;
  if (stack_.size() != 1) {
    return Internal("canonical encoder: " + std::to_string(stack_.size() - 1) +
                    " record(s)/list(s) not closed, innermost '" + path_.back() + "'");
  }
  std::string out(kHeader);
  PutString(out, model_version_);
  Encode(*root_, out);
  return out;
}

StatusOr<std::string> CanonicalEncoder::CacheKey() const {
  StatusOr<std::string> bytes = Finish();
  if (!bytes.ok()) return bytes.status();
  return Sha256Hex(*bytes);
}

std::string CanonicalEncoder::DebugString() const {
  std::string out = "model_version: \"" + model_version_ + "\"\n";
  Debug(*root_, 0, out);
  return out;
}

}  // namespace weft::server
