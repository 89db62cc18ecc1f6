// The phase functions of all bands on one common grid of mu = cos theta, so that one lookup gives
// every band's density at a sampled angle (what the spectral MIS weights need at each scattering).
//
// Each band's density is the piecewise-linear interpolant in mu of its source phase function at the
// common nodes, renormalised to 2 pi * integral = 1. Eval/EvalAll return exactly that interpolant and
// Sample inverts its exact (piecewise quadratic) CDF, so sampling and evaluation agree exactly; the
// re-tabulation error against the source (a few 1e-4 of g for Mie lobes of width >~ 1e-3 rad) is a
// property of the grid, reported by MaxMeanCosineError().
// Nodes: uniform in theta (n_uniform intervals) plus geometric refinement towards theta = 0 and pi
// down to 1e-5 rad (forward diffraction peaks).
// Thread safety: immutable after construction.
#pragma once

#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/base/status.h"
#include "core/medium/phase.h"

namespace weft::thread {

class SpectralPhaseTable {
 public:
  SpectralPhaseTable() = default;
  // One entry per band; a null entry (a band without scattering) gets the isotropic density.
  static StatusOr<SpectralPhaseTable> Build(
      const std::vector<std::shared_ptr<const PhaseFunction>>& phases, int n_uniform = 2048);

  size_t bands() const { return bands_; }
  size_t nodes() const { return mus_.size(); }
  // True when every band has the same density (the phase ratio of the MIS weights is then 1).
  bool identical() const { return identical_; }

  // Density (1/sr) of band b at mu in [-1, 1].
  double Eval(size_t b, double mu) const;
  // Densities of every band at mu, written to out[0..bands).
  void EvalAll(double mu, double* out) const;
  // mu distributed with density 2 pi Eval(b, .) from u in [0, 1).
  double Sample(size_t b, double u) const;

  // The two table rows around mu and the interpolation weight: EvalAll(mu, out) writes
  // out[b] = v0[b] * (1 - t) + v1[b] * t (the same bits), for loops that fuse the interpolation
  // with other per-band work (tracer.h, band_math.h).
  struct Rows {
    const double* v0;
    const double* v1;
    double t;
  };
  Rows Locate(double mu) const;
  // Sample(b, u), and in *rows Locate() of the result, found without a second search (the
  // sampled interval is reused; identical rows and weight, or the same interpolated values).
  double SampleRows(size_t b, double u, Rows* rows) const;
  // SampleRows for count values of u at once: mu[i], rows[i] as SampleRows(b, u[i], &rows[i]),
  // the same bits. The table reads of the count samples are issued ahead (prefetches of the
  // guide entries, then of the nodes and rows), so their cache misses overlap instead of
  // following one another (they were most of the sampling time in the cotton example).
  void SampleRowsBatch(size_t b, const double* u, size_t count, double* mu, Rows* rows) const;
  // The sampling half of SampleRowsBatch, for callers that may not need every sample's rows (the
  // tracer's forced exits rouletted before their per-band work): mu[i] = Sample(b, u[i]) (the same
  // bits) and lo[i] its interval, with the guide and node reads prefetched but not the rows.
  // RowsAt(b, mu[i], lo[i]) then gives what SampleRows would have written (the same bits), and
  // PrefetchRows(lo[i]) issues its reads ahead. The searches are scalar; the solves of up to 16
  // samples within their intervals run 4 per vector (vec4.h: AVX2 or the baseline, SampleAt's
  // operations lane by lane, so the same bits).
  void SampleBatch(size_t b, const double* u, size_t count, double* mu, uint32_t* lo) const;
  Rows RowsAt(size_t b, double mu, size_t lo) const;
  void PrefetchRows(size_t lo) const {
    const char* row = reinterpret_cast<const char*>(&values_[lo * bands_]);
    const size_t bytes = 2 * bands_ * sizeof(double);
    for (size_t off = 0; off < bytes; off += 64) __builtin_prefetch(row + off);
    __builtin_prefetch(row + bytes - 1);
  }
  // Prefetches for a coming SampleRows(b, u): PrefetchGuide issues the read of u's guide entry;
  // PrefetchNode (later, once that entry has arrived) reads it and issues the reads of the node and
  // the rows the sample will most likely use (those of a guide bin that holds no node).
  void PrefetchGuide(size_t b, double u) const { __builtin_prefetch(&batch_guide_[b * kCdfGuide + GuideBin(u)]); }
  void PrefetchNode(size_t b, double u) const {
    const size_t lo = GuessedNode(b, u);
    __builtin_prefetch(&cnodes_[b * mus_.size() + lo]);
    __builtin_prefetch(&cnodes_[b * mus_.size() + lo + 1]);
    PrefetchRows(lo);
  }
  // Lower bounds of the density ratios p_k(mu) / p_h(mu) over all mu in [-1, 1] where p_h(mu) >
  // 0: RatioMin(h)[k] <= p_k / p_h (rows of bands() values, RatioMin(h)[h] = 1; the rows of all h
  // are contiguous, [h * bands + k]). Exact for the tabulated densities: on each interval both are
  // linear in mu, so their ratio is monotone and its extremes lie at the nodes.
  const double* RatioMin(size_t h) const { return &ratio_min_[h * bands_]; }
  // The same bounds per group of bands (band_math.h, ForcedRatioBound): the bands in groups of
  // RatioGroupSize() consecutive ones (1 up to 16 bands, i.e. exact; 4 up to 256; more beyond: at
  // most 64 groups), GroupRatioMin()[g * bands + h] = min over k in group g of RatioMin(h)[k] and
  // OwnGroupRatioMin()[h] = that of h's own group.
  size_t RatioGroupSize() const { return ratio_group_; }
  // The least of all those bounds, min over h, k of RatioMin(h)[k] (<= 1): a bound of every ratio
  // p_k / p_h, for a cheaper, looser bound than ForcedRatioBound's (tracer.h, B0).
  double MinRatio() const { return min_ratio_; }
  const double* GroupRatioMin() const { return group_ratio_min_.data(); }
  const double* OwnGroupRatioMin() const { return own_group_ratio_min_.data(); }
  // The table itself (for tests): node i's mu (increasing, -1 first, 1 last), and band b's CDF
  // P(cos theta <= mu_i) and density there.
  double NodeMu(size_t i) const { return mus_[i]; }
  double NodeCdf(size_t b, size_t i) const { return cnodes_[b * mus_.size() + i].cdf; }
  double NodeDensity(size_t b, size_t i) const { return cnodes_[b * mus_.size() + i].v; }
  double MeanCosine(size_t b) const { return g_[b]; }
  // max over bands of |g(table) - g(source)|.
  double MaxMeanCosineError() const { return g_error_; }

 private:
  size_t Interval(double mu) const;  // i with mus_[i] <= mu <= mus_[i+1]
  // Guide tables (index acceleration only: the searches return what a search of the whole array
  // would). mu_guide_[j] = first node index i with mus_[i+1] > -1 + j * 2 / kGuide (the interval
  // of mu = -1 + j * 2 / kGuide); cdf_guide_[b * (kCdfGuide + 1) + j] likewise for band b's CDF at
  // u = j / kCdfGuide. The CDF's guide is finer (4096 bins, 16 KB per band): most bins then
  // hold no node, so a sample reads one guide entry and one node, with no search (its cache
  // misses were most of Sample's time in the cotton example, whose tallies evict the tables).
  static constexpr size_t kGuide = 1024;
  static constexpr size_t kCdfGuide = 4096;
  std::vector<uint32_t> mu_guide_, cdf_guide_;
  // SampleBatch's form of the CDF guide ([band * kCdfGuide + j], 2 bytes: 8 KB per band): the
  // interval lo of the bin's start (g0 - 1 clamped to [0, nodes - 2], g0 = cdf_guide_[j]) in the
  // low 14 bits, and in the top two what a sample u of the bin needs: kBinFixed, lo itself (the bin
  // holds no node, or its one node cannot move the clamped result); kBinStep, lo or lo + 1 (the
  // bin holds node g0 = lo + 1 alone: lo + 1 when u >= its CDF, no branch); kBinSearch, a search
  // of the bin's nodes (every bin of a table of more than 2^14 + 1 nodes).
  static constexpr uint32_t kBinFixed = 0, kBinStep = 1, kBinSearch = 2, kBinLoBits = 14,
                            kBinLoMask = (uint32_t{1} << kBinLoBits) - 1;
  std::vector<uint16_t> batch_guide_;
  // The interval of a sample u of band b's guide bin j (entry = its batch_guide_ entry): the
  // interval SampleAt's search of the whole CDF finds.
  size_t IntervalIn(size_t b, size_t j, uint32_t entry, double u) const;
  size_t bands_ = 0;
  bool identical_ = true;
  std::vector<double> mus_;
  std::vector<double> values_;  // [node * bands + band], normalised
  std::vector<double> cdf_;     // [band * nodes + node]: P(cos theta <= mus_[node]), contiguous per band
  // What Sample reads at a node, contiguous per band ([band * nodes + node]): the CDF at the node
  // and the band's density there, 16 bytes (a sample's interval [lo, lo + 1] is 32 contiguous
  // bytes, most often one cache line; 33 KB per band for the 2,075 nodes of the default grid). The
  // nodes' mu are mus_ (shared by all bands); the interval's width mus_[lo + 1] - mus_[lo] and the
  // quadratic coefficient 0.5 (v1 - v0) / dm are evaluated per sample, by the expressions the
  // table used to store (the same bits). (A 48-byte node with those precomputed, session 7, made
  // the hero's sampling data 3x larger, and its cache misses were most of the sampling's time.)
  struct CdfNode {
    double cdf, v;
  };
  std::vector<CdfNode> cnodes_;
  double SampleAt(size_t b, double u, size_t* lo) const;
  std::vector<double> ratio_min_;  // [h * bands + k]
  size_t ratio_group_ = 4;
  double min_ratio_ = 1;
  std::vector<double> group_ratio_min_;  // [g * bands + h]
  std::vector<double> own_group_ratio_min_;
  // floor(u kCdfGuide) in [0, kCdfGuide - 1] (u < 0 and NaN: 0; u >= 1: the last bin), u clamped to
  // [0, 1] first so that the conversion is a plain signed one.
  static size_t GuideBin(double u) {
    const double x = std::min(std::max(0.0, u), 1.0) * static_cast<double>(kCdfGuide);
    return std::min(kCdfGuide - 1, static_cast<size_t>(static_cast<int64_t>(x)));
  }
  // The interval a sample of u most likely lands in (its guide entry's node; exact when the
  // guide bin holds no node): what the batch samplers prefetch.
  size_t GuessedNode(size_t b, double u) const {
    return batch_guide_[b * kCdfGuide + GuideBin(u)] & kBinLoMask;
  }
  std::vector<double> g_;
  double g_error_ = 0;
};

}  // namespace weft::thread
