// Little-endian fixed-width integers and IEEE-754 doubles as their bit patterns (so doubles
// survive exactly), sparse (index, value) vectors: the byte layer of the task tallies
// (thread_tally.h) and the cache slices (thread_slices.h). A ByteReader's methods return false on
// truncated or malformed input instead of reading past the end.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace weft::server {

class ByteWriter {
 public:
  void U64(uint64_t v) {
    char b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<char>((v >> (8 * i)) & 0xff);
    out_.append(b, 8);
  }
  void F64(double v) {
    uint64_t u;
    std::memcpy(&u, &v, 8);
    U64(u);
  }
  void Sparse(const std::vector<double>& v) {
    U64(v.size());
    uint64_t nnz = 0;
    for (double x : v) nnz += (x != 0 || std::signbit(x)) ? 1 : 0;
    U64(nnz);
    for (size_t i = 0; i < v.size(); ++i)
      if (v[i] != 0 || std::signbit(v[i])) {
        U64(i);
        F64(v[i]);
      }
  }
  std::string Take() { return std::move(out_); }
  void Raw(const char* p, size_t n) { out_.append(p, n); }

 private:
  std::string out_;
};

class ByteReader {
 public:
  explicit ByteReader(const std::string& s) : s_(s) {}
  bool U64(uint64_t* v) {
    if (s_.size() - pos_ < 8) return false;
    uint64_t r = 0;
    for (int i = 0; i < 8; ++i) r |= static_cast<uint64_t>(static_cast<unsigned char>(s_[pos_ + i])) << (8 * i);
    pos_ += 8;
    *v = r;
    return true;
  }
  bool F64(double* v) {
    uint64_t u;
    if (!U64(&u)) return false;
    std::memcpy(v, &u, 8);
    return true;
  }
  bool Sparse(std::vector<double>* v) {
    uint64_t n, nnz;
    if (!U64(&n) || !U64(&nnz) || n > (1ull << 32) || nnz > n) return false;
    v->assign(n, 0.0);
    for (uint64_t k = 0; k < nnz; ++k) {
      uint64_t i;
      double x;
      if (!U64(&i) || !F64(&x) || i >= n) return false;
      (*v)[i] = x;
    }
    return true;
  }
  bool Raw(char* p, size_t n) {
    if (s_.size() - pos_ < n) return false;
    std::memcpy(p, s_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  bool done() const { return pos_ == s_.size(); }

 private:
  const std::string& s_;
  size_t pos_ = 0;
};

}  // namespace weft::server
