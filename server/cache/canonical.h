// CanonicalEncoder: a deterministic byte string for a tree of named fields, whose SHA-256 is the
// cache key of a job.
//
// What goes in is the caller's decision. The server feeds everything that affects the physics,
// after filling in defaults and normalising units (so "600 nm" and an unset wavelength that
// defaults to 600 nm give the same key), and leaves out what does not: job names, priorities,
// labels, request ids, and (see docs/service-storage.md) the subset of incident directions and
// bands requested and the photon budget, because the result cache stores entries per
// (direction, band) with their photon count. The model version is always part of the encoding:
// a new engine version never serves results of an old one.
//
// Encoding (version "WEFTCANON1"): the header, the model version, then the root record.
//   int    'i' + 8 bytes big-endian two's complement
//   uint   'u' + 8 bytes big-endian (seeds and other uint64 fields; a distinct tag from int)
//   bool   'b' + 1 byte (0 or 1)
//   double 'd' + 8 bytes big-endian IEEE-754 bits. NaN and -0.0 are rejected (InvalidArgument
//          naming the field): NaN has many bit patterns and -0.0 == 0.0 compares equal, so either
//          would let equal specs get different keys. +-infinity is accepted.
//   string 's' + 8-byte big-endian length + bytes (any bytes; not required to be UTF-8)
//   record 'r' + 8-byte count + for each field, in bytewise order of names: name as a string
//          (without tag) + value. Field order is therefore fixed by the names, not by call order.
//   list   'l' + 8-byte count + elements in the order given (order is meaningful in a list).
// Every value is self-delimiting, so two different trees never encode to the same bytes.
//
// Usage:
//   CanonicalEncoder enc("weft-engine/1");
//   enc.BeginRecord("thread").Double("radius_um", 50).BeginList("wavelengths_nm");
//   enc.Double("", 450).Double("", 550).End().End();
//   StatusOr<std::string> key = enc.CacheKey();
// Inside a list, elements are unnamed: pass "" as the name. Inside a record names must be
// non-empty and unique. The first error (bad value, duplicate field, misuse) is kept, later calls
// are ignored, and Finish()/CacheKey() return it. Error fields are paths: "thread.layers[1].n".
//
// Thread safety: a value type used by one thread. Not copyable (it owns a tree), movable.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/status.h"

namespace weft::server {

class CanonicalEncoder {
 public:
  explicit CanonicalEncoder(std::string_view model_version);
  ~CanonicalEncoder();
  CanonicalEncoder(CanonicalEncoder&&) noexcept;
  CanonicalEncoder& operator=(CanonicalEncoder&&) noexcept;
  CanonicalEncoder(const CanonicalEncoder&) = delete;
  CanonicalEncoder& operator=(const CanonicalEncoder&) = delete;

  CanonicalEncoder& Int(std::string_view name, int64_t value);
  CanonicalEncoder& Uint(std::string_view name, uint64_t value);
  CanonicalEncoder& Bool(std::string_view name, bool value);
  CanonicalEncoder& Double(std::string_view name, double value);
  CanonicalEncoder& String(std::string_view name, std::string_view value);
  // Open a nested record or list; close it with End().
  CanonicalEncoder& BeginRecord(std::string_view name);
  CanonicalEncoder& BeginList(std::string_view name);
  CanonicalEncoder& End();

  // The canonical bytes, or the first error. REQUIRES: every Begin* closed (else Internal).
  // May be called more than once.
  StatusOr<std::string> Finish() const;
  // Sha256Hex(Finish()).
  StatusOr<std::string> CacheKey() const;
  // Indented text of the tree in canonical order, for logs and for answering "why did the key
  // change?". Not used for hashing.
  std::string DebugString() const;

  struct Node;

 private:
  Node* Add(std::string_view name, char tag);
  std::string PathOf(std::string_view name) const;

  std::string model_version_;
  std::unique_ptr<Node> root_;
  std::vector<Node*> stack_;  // open records/lists; stack_[0] is root_
  std::vector<std::string> path_;  // path segment of each open container after the root
  Status error_;
};

}  // namespace weft::server
