// Conservative 1-2-1 diffusion filter that widens the deposition kernel (physics.md §5.5, two-step
// filter [CD13, SX15]), and the resulting kernel width.
#pragma once
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "lbdem/coupling/kernels/interpolation.hpp"

namespace lbdem::coupling {

namespace detail {

/// Open links of a grid along each axis: up[a][node] = 1 when the link node → node + e_a is
/// open (both nodes fluid, inside the box or across a periodic end), else 0; dn likewise for
/// node − e_a. Built once per grid (the solid pattern does not change).
/// uniform[a][row] = 1 when every node of the row along x (row = j + n1·k) has the same pair of
/// masks along a (along x: every node but the two end ones, whose neighbours wrap or are
/// closed). Such a row is swept as one flat run with its first such node's weights: the same
/// expression per value as node by node, so the same bits.
struct FilterLinks {
  std::array<std::vector<double>, 3> up, dn;
  std::array<std::vector<std::uint8_t>, 3> uniform;
};

inline FilterLinks filter_links(const Grid& g) {
  FilterLinks l;
  const std::int64_t n0 = g.n[0], n1 = g.n[1], n2 = g.n[2], nbox = n0 * n1 * n2;
  const std::int64_t stride[3] = {1, n0, n0 * n1};
  for (int axis = 0; axis < 3; ++axis) {
    l.up[axis].assign(std::size_t(nbox), 0.0);
    l.dn[axis].assign(std::size_t(nbox), 0.0);
    const std::int64_t na = g.n[axis];
    if (na < 2) continue;
    for (std::int64_t node = 0; node < nbox; ++node) {
      const std::int64_t c[3] = {node % n0, (node / n0) % n1, node / (n0 * n1)};
      const std::int64_t pos = c[axis];
      if (!is_fluid(g, node)) continue;
      const std::int64_t up = pos + 1 < na       ? node + stride[axis]
                              : g.periodic[axis] ? node - (na - 1) * stride[axis]
                                                 : -1;
      const std::int64_t dn = pos > 0            ? node - stride[axis]
                              : g.periodic[axis] ? node + (na - 1) * stride[axis]
                                                 : -1;
      l.up[axis][std::size_t(node)] = up >= 0 && is_fluid(g, up) ? 1.0 : 0.0;
      l.dn[axis][std::size_t(node)] = dn >= 0 && is_fluid(g, dn) ? 1.0 : 0.0;
    }
  }
  const std::int64_t rows = n1 * n2;
  for (int axis = 0; axis < 3; ++axis) {
    l.uniform[axis].assign(std::size_t(rows), 0);
    const std::int64_t lo = axis == 0 ? 1 : 0, hi = axis == 0 ? n0 - 1 : n0;
    if (g.n[axis] < 2 || hi <= lo) continue;
    for (std::int64_t row = 0; row < rows; ++row) {
      const std::size_t first = std::size_t(row * n0 + lo);
      const double u0 = l.up[axis][first], d0 = l.dn[axis][first];
      bool same = true;
      for (std::int64_t i = row * n0 + lo; i < row * n0 + hi; ++i)
        same = same && l.up[axis][std::size_t(i)] == u0 && l.dn[axis][std::size_t(i)] == d0;
      l.uniform[axis][std::size_t(row)] = same;
    }
  }
  return l;
}

/// One 1-2-1 sweep along `axis` of the nodes of one row, in → out (distinct buffers), C
/// components per node:
/// out = c + ¼ m_up (in_up − c) + ¼ m_dn (in_dn − c) with the 0/1 link masks, branch-free.
/// Every output value is computed on its own from `in`: thread-count independent.
template <int C>
inline void sweep_row(const Grid& g, const FilterLinks& l, int axis, std::int64_t row,
                      const double* in, double* out, int comps_rt) {
  const int comps = C > 0 ? C : comps_rt;
  const std::int64_t n0 = g.n[0], n1 = g.n[1];
  const std::int64_t stride = axis == 0 ? 1 : (axis == 1 ? n0 : n0 * n1);
  const std::int64_t na = g.n[axis];
  const bool wrap = g.periodic[axis];
  const double* mu = l.up[axis].data();
  const double* md = l.dn[axis].data();
  const std::int64_t base = n0 * row;
  // neighbour offsets (in nodes) for this row; for axis 0 only the two end nodes differ
  std::int64_t off_up = stride, off_dn = -stride;
  if (axis > 0) {
    const std::int64_t pos = axis == 1 ? row % n1 : row / n1;
    if (pos + 1 >= na) off_up = wrap ? -(na - 1) * stride : 0;  // mask is 0 where closed
    if (pos == 0) off_dn = wrap ? (na - 1) * stride : 0;
  }
  const auto one = [&](std::int64_t i, std::int64_t ou, std::int64_t od) {
    const std::int64_t node = base + i;
    const double a = 0.25 * mu[node], b = 0.25 * md[node];
    const double* c = in + comps * node;
    const double* cu = in + comps * (node + ou);
    const double* cd = in + comps * (node + od);
    double* o = out + comps * node;
    for (int q = 0; q < comps; ++q) o[q] = c[q] + a * (cu[q] - c[q]) + b * (cd[q] - c[q]);
  };
  const bool uniform = l.uniform[axis][std::size_t(row)];
  const std::int64_t first = base + (axis == 0 && n0 > 1 ? 1 : 0);  // the row's first such node
  const double ra = 0.25 * mu[first], rb = 0.25 * md[first];
  const double* c = in + comps * base;
  double* o = out + comps * base;
  if (axis == 0) {
    // the end nodes: the neighbour across the end wraps, or is closed (mask 0)
    one(0, n0 > 1 ? 1 : 0, wrap ? n0 - 1 : 0);
    if (n0 > 1) one(n0 - 1, wrap ? -(n0 - 1) : 0, -1);
    if (uniform) {
      // the interior nodes' masks all alike: one flat run, neighbours ±comps values away
      const std::int64_t m = comps * (n0 - 2);
      const double* __restrict cc = c + comps;
      double* __restrict oo = o + comps;
      for (std::int64_t e = 0; e < m; ++e)
        oo[e] = cc[e] + ra * (cc[e + comps] - cc[e]) + rb * (cc[e - comps] - cc[e]);
    } else {
      for (std::int64_t i = 1; i + 1 < n0; ++i) one(i, 1, -1);
    }
  } else if (uniform) {
    // every node's masks alike: the row's neighbours are whole rows, one flat run
    const std::int64_t m = comps * n0;
    const double* __restrict cu = c + comps * off_up;
    const double* __restrict cd = c + comps * off_dn;
    double* __restrict oo = o;
    for (std::int64_t e = 0; e < m; ++e) oo[e] = c[e] + ra * (cu[e] - c[e]) + rb * (cd[e] - c[e]);
  } else {
    for (std::int64_t i = 0; i < n0; ++i) one(i, off_up, off_dn);
  }
}

/// One sweep along `axis` over the whole grid, in → out; OpenMP over rows.
template <int C>
inline void sweep_121(const Grid& g, const FilterLinks& l, int axis, const double* in, double* out,
                      int comps) {
  const std::int64_t rows = std::int64_t{g.n[1]} * g.n[2];
#pragma omp parallel for schedule(static)
  for (std::int64_t row = 0; row < rows; ++row) sweep_row<C>(g, l, axis, row, in, out, comps);
}

inline void sweep_121(const Grid& g, const FilterLinks& l, int axis, const double* in, double* out,
                      int comps) {
  switch (comps) {
    case 1:
      return sweep_121<1>(g, l, axis, in, out, comps);
    case 3:
      return sweep_121<3>(g, l, axis, in, out, comps);
    case 5:
      return sweep_121<5>(g, l, axis, in, out, comps);
    case 7:
      return sweep_121<7>(g, l, axis, in, out, comps);
    default:
      return sweep_121<0>(g, l, axis, in, out, comps);
  }
}

}  // namespace detail

/// `passes` passes of the conservative 1-2-1 filter, one sweep per axis and pass:
/// out_j = in_j + ¼(in_{j+1} − in_j)·open(j,j+1) + ¼(in_{j−1} − in_j)·open(j−1,j); a link is open
/// when both nodes are fluid and inside the box (periodic axes wrap; zero flux across walls and
/// solid nodes). Passes 0, 2, 4… sweep x, y, z and passes 1, 3… sweep z, y, x: for an even
/// `passes` the sequence is a palindrome and D is its own adjoint for any mask; for an odd one
/// only where the sweeps commute (no interior solids), and `adjoint = true` gives the exact D^T.
/// Conservative (Σ unchanged to round-off); a constant on the fluid nodes stays bitwise constant;
/// solid-node values are left as they are. In place on `comps` interleaved components per node
/// (field[comps*node + c]), `scratch` the second buffer; OpenMP over rows, thread-count
/// independent.
inline void diffuse(const Grid& g, const detail::FilterLinks& links, int passes, double* field,
                    int comps, std::vector<double>& scratch, bool adjoint = false) {
  if (passes <= 0 || comps <= 0) return;
  const std::int64_t size = std::int64_t{comps} * g.n[0] * g.n[1] * g.n[2];
  if (static_cast<std::int64_t>(scratch.size()) < size) scratch.resize(size);
  const int naxes = g.dim == 2 ? 2 : 3;
  const bool flip = adjoint && passes % 2 == 1;
  double* src = field;
  double* dst = scratch.data();
  for (int p = 0; p < passes; ++p) {
    const bool forward = (p % 2 == 0) != flip;
    for (int s = 0; s < naxes; ++s) {
      const int axis = forward ? s : naxes - 1 - s;
      if (g.n[axis] < 2) continue;  // no links along this axis: the sweep is the identity
      detail::sweep_121(g, links, axis, src, dst, comps);
      double* t = src;
      src = dst;
      dst = t;
    }
  }
  if (src == field) return;
#pragma omp parallel for schedule(static)
  for (std::int64_t e = 0; e < size; ++e) field[e] = src[e];
}

/// The same, building the link masks for this call (tests, one-off use); a caller that filters
/// every step keeps a detail::FilterLinks of its grid.
inline void diffuse(const Grid& g, int passes, double* field, int comps,
                    std::vector<double>& scratch, bool adjoint = false) {
  if (passes <= 0 || comps <= 0) return;
  diffuse(g, detail::filter_links(g), passes, field, comps, scratch, adjoint);
}

/// Standard deviation per axis, in cells, of a kernel deposit after `passes` filter passes
/// (periodic/unbounded lattice): sqrt(v_k + passes/2), each pass adding variance ½.
/// v_k = kernel variance averaged over sub-cell positions s, which is ∫ r²φ(r) dr because the
/// shifted lattices j − s, s ∈ [0,1), tile the line once. Hat: 1/6. Peskin-4, exactly: the
/// polynomial parts give 1/2 + 25/6; with u = r − ½ resp. r − 3/2 both square roots become
/// 2√(½ − u²) on |u| ≤ ½, the u² terms cancel and the rest is −4∫√(½ − u²)du = −4(¼ + π/8);
/// so v = 2·⅛(14/3 − 1 − π/2) = 11/12 − π/8 ≈ 0.5239676 (checked by quadrature in the tests).
inline double filter_sigma(Kernel k, int passes) {
  const double v = k == Kernel::kHat ? 1.0 / 6.0 : 11.0 / 12.0 - std::acos(-1.0) / 8.0;
  return std::sqrt(v + 0.5 * passes);
}

}  // namespace lbdem::coupling
