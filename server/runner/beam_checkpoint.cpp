#include "server/runner/beam_checkpoint.h"

#include <type_traits>
#include <vector>

#include "server/runner/byte_codec.h"

namespace weft::server {
namespace {

constexpr uint64_t kMagic = 0x31746b6362746677ULL;  // "wftbckt1"

template <class T>
void SparseInts(ByteWriter& w, const std::vector<T>& v) {
  uint64_t nnz = 0;
  for (T x : v) nnz += x != 0 ? 1 : 0;
  w.U64(v.size());
  w.U64(nnz);
  for (size_t i = 0; i < v.size(); ++i)
    if (v[i] != 0) {
      w.U64(i);
      w.U64(static_cast<uint64_t>(v[i]));
    }
}

template <class T>
bool SparseInts(ByteReader& r, std::vector<T>* v) {
  uint64_t n, nnz;
  if (!r.U64(&n) || !r.U64(&nnz) || n > (1ull << 32) || nnz > n) return false;
  v->assign(n, 0);
  for (uint64_t k = 0; k < nnz; ++k) {
    uint64_t i, x;
    if (!r.U64(&i) || !r.U64(&x) || i >= n) return false;
    (*v)[i] = static_cast<T>(x);
  }
  return true;
}

}  // namespace

std::string EncodeBeamCheckpoint(const thread::BeamState& st, uint64_t seed, uint64_t budget) {
  ByteWriter w;
  w.U64(kMagic);
  w.U64(seed);
  w.U64(budget);
  w.U64(st.rounds);
  w.U64(st.rounds_total);
  w.U64(st.photons);
  const thread::TraceCounters& c = st.counters;
  for (uint64_t x : {c.photons, c.collisions, c.collisions_after_first, c.wall_hits, c.exits, c.roulette_kills,
                     c.step_limit, static_cast<uint64_t>(c.max_order)})
    w.U64(x);
  SparseInts(w, st.s1);
  SparseInts(w, st.s2);
  SparseInts(w, st.tallies);
  SparseInts(w, st.frac_n);
  w.Sparse(st.frac);
  w.Sparse(st.cross);
  return w.Take();
}

std::optional<thread::BeamState> DecodeBeamCheckpoint(const std::string& bytes, uint64_t seed, uint64_t budget) {
  ByteReader r(bytes);
  uint64_t magic, s, b;
  if (!r.U64(&magic) || magic != kMagic || !r.U64(&s) || s != seed || !r.U64(&b) || b != budget) return std::nullopt;
  thread::BeamState st;
  thread::TraceCounters& c = st.counters;
  uint64_t max_order;
  if (!r.U64(&st.rounds) || !r.U64(&st.rounds_total) || !r.U64(&st.photons) || !r.U64(&c.photons) ||
      !r.U64(&c.collisions) || !r.U64(&c.collisions_after_first) || !r.U64(&c.wall_hits) || !r.U64(&c.exits) ||
      !r.U64(&c.roulette_kills) || !r.U64(&c.step_limit) || !r.U64(&max_order))
    return std::nullopt;
  c.max_order = static_cast<int>(max_order);
  if (!SparseInts(r, &st.s1) || !SparseInts(r, &st.s2) || !SparseInts(r, &st.tallies) ||
      !SparseInts(r, &st.frac_n) || !r.Sparse(&st.frac) || !r.Sparse(&st.cross) || !r.done())
    return std::nullopt;
  return st;
}

}  // namespace weft::server
