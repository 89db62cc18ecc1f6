// SHA-256 (FIPS 180-4) through OpenSSL's EVP interface: the digest that names cache blobs and
// forms cache keys. Output is 64 lowercase hex characters.
// Thread safety: the free functions are thread-safe; a Sha256Hasher is a value used by one thread.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace weft::server {

// Lowercase hex SHA-256 of `bytes`. Sha256Hex("abc") ==
// "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad".
std::string Sha256Hex(std::string_view bytes);

// True if `s` is 64 lowercase hex characters (the form Sha256Hex returns).
bool IsSha256Hex(std::string_view s);

// Incremental hashing for data that arrives in pieces (files read in chunks).
class Sha256Hasher {
 public:
  Sha256Hasher();
  ~Sha256Hasher();
  Sha256Hasher(Sha256Hasher&&) noexcept;
  Sha256Hasher& operator=(Sha256Hasher&&) noexcept;
  Sha256Hasher(const Sha256Hasher&) = delete;
  Sha256Hasher& operator=(const Sha256Hasher&) = delete;

  void Update(std::string_view bytes);
  // Returns the hex digest and resets the hasher for reuse.
  std::string FinishHex();

 private:
  struct Ctx;
  std::unique_ptr<Ctx> ctx_;
};

}  // namespace weft::server
