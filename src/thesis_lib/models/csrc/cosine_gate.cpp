// Fused CPU kernels for the causal CGLSTM's cosine-gated output (thesis Eq. 6.5-6.8).
//
// Rows are time-major, n = t * B + b (nn.LSTM's own memory order), H features each; hp is
// the previous step's h (h0 at t = 0):
//   g_co = im.h / max(|im||h|, eps),  g_ic = im.hp / max(|im||hp|, eps)
//   u = h + im * g_ic,  ht = u * g_co,  z = W1 ht + W2 h + b,  y = z * g_co
// The matmuls stay in PyTorch (BLAS); these kernels do the per-row work around them, one
// pass each where eager PyTorch needs ~40. Autograd wiring and the pure-PyTorch reference:
// thesis_lib/models/cosine_gate.py.
#include <torch/extension.h>
#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace {

// stats columns: |im|, |h|, |hp|, g_co, g_ic
template <typename T>
void forward_kernel(const T* im, const T* h, const T* h0, T* ht, T* stats, int64_t S,
                    int64_t B, int64_t H, T eps) {
  at::parallel_for(0, S * B, 64, [&](int64_t n0, int64_t n1) {
    for (int64_t n = n0; n < n1; ++n) {
      const T *x = im + n * H, *y = h + n * H;
      const T* p = n >= B ? y - B * H : h0 + n * H;
      T xx = 0, yy = 0, pp = 0, xy = 0, xp = 0;  // five sums in one pass
#pragma omp simd reduction(+ : xx, yy, pp, xy, xp)
      for (int64_t i = 0; i < H; ++i) {
        xx += x[i] * x[i], yy += y[i] * y[i], pp += p[i] * p[i];
        xy += x[i] * y[i], xp += x[i] * p[i];
      }
      const T a = std::sqrt(xx), nb = std::sqrt(yy), c = std::sqrt(pp);
      const T g_co = xy / std::max(a * nb, eps), g_ic = xp / std::max(a * c, eps);
      T* __restrict__ o = ht + n * H;
#pragma omp simd
      for (int64_t i = 0; i < H; ++i) o[i] = (y[i] + x[i] * g_ic) * g_co;
      T* s = stats + n * 5;
      s[0] = a, s[1] = nb, s[2] = c, s[3] = g_co, s[4] = g_ic;
    }
  });
}

template <typename T>
void scale_kernel(const T* z, const T* stats, T* y, int64_t N, int64_t H) {
  at::parallel_for(0, N, 64, [&](int64_t n0, int64_t n1) {
    for (int64_t n = n0; n < n1; ++n) {
      const T g = stats[n * 5 + 3];
#pragma omp simd
      for (int64_t i = 0; i < H; ++i) y[n * H + i] = z[n * H + i] * g;
    }
  });
}

// gz = gy * g_co and s = gy . z per row; gy is read through strides (it may be a
// broadcast view, as the gradient of a sum is).
template <typename T>
void scale_backward_kernel(const T* gy, int64_t st, int64_t sb, int64_t sh, const T* z,
                           const T* stats, T* gz, T* s, int64_t S, int64_t B, int64_t H) {
  at::parallel_for(0, S * B, 64, [&](int64_t n0, int64_t n1) {
    for (int64_t n = n0; n < n1; ++n) {
      const T g = stats[n * 5 + 3];
      const T* a = gy + (n / B) * st + (n % B) * sb;
      const T* zr = z + n * H;
      T* o = gz + n * H;
      T acc = 0;
#pragma omp simd reduction(+ : acc)
      for (int64_t i = 0; i < H; ++i) {
        o[i] = a[i * sh] * g;
        acc += a[i * sh] * zr[i];
      }
      s[n] = acc;
    }
  });
}

// dL/dim, and dL/dh less its W2^T gz term (added by the caller's addmm_), and dL/dh0.
// Steps run last to first; gh0 doubles as the carry: dL/dhp of step t, owed to h of t - 1.
template <typename T>
void backward_kernel(const T* g_ht, const T* s_co0, const T* im, const T* h, const T* h0,
                     const T* stats, T* gim, T* gh, T* gh0, int64_t S, int64_t B, int64_t H,
                     T eps) {
  const T tiny = static_cast<T>(1e-30);
  std::fill(gh0, gh0 + B * H, T(0));
  for (int64_t t = S - 1; t >= 0; --t) {
    at::parallel_for(0, B, 16, [&](int64_t b0, int64_t b1) {
      for (int64_t b = b0; b < b1; ++b) {
        const int64_t n = t * B + b;
        const T *x = im + n * H, *y = h + n * H, *g = g_ht + n * H;
        const T* p = t > 0 ? y - B * H : h0 + b * H;
        const T* st = stats + n * 5;
        const T a = st[0], nb = st[1], c = st[2], g_co = st[3], g_ic = st[4];
        T s_co = s_co0[n], s_ic = 0;
#pragma omp simd reduction(+ : s_co, s_ic)
        for (int64_t i = 0; i < H; ++i) {
          s_co += g[i] * (y[i] + x[i] * g_ic);
          s_ic += g[i] * x[i];
        }
        s_ic *= g_co;
        // Where a vector is (near) zero its gate is held at ~0 and passes no gradient.
        const T den_co = a * nb, den_ic = a * c;
        const bool m_co = den_co > eps, m_ic = den_ic > eps;
        const T k_co = m_co ? s_co / den_co : T(0), k_ic = m_ic ? s_ic / den_ic : T(0);
        const T r_co = m_co ? s_co * g_co : T(0), r_ic = m_ic ? s_ic * g_ic : T(0);
        const T ra = (r_co + r_ic) / std::max(a * a, tiny);
        const T rh = r_co / std::max(nb * nb, tiny), rp = r_ic / std::max(c * c, tiny);
        T *__restrict__ gx = gim + n * H, *__restrict__ gy = gh + n * H;
        T* __restrict__ carry = gh0 + b * H;
#pragma omp simd
        for (int64_t i = 0; i < H; ++i) {
          const T gu = g[i] * g_co;
          gx[i] = gu * g_ic + y[i] * k_co + p[i] * k_ic - x[i] * ra;
          gy[i] = gu + x[i] * k_co - y[i] * rh + carry[i];
          carry[i] = x[i] * k_ic - p[i] * rp;
        }
      }
    });
  }
}

void check(const torch::Tensor& t, const char* name, const torch::Tensor& like) {
  TORCH_CHECK(t.device().is_cpu(), name, " must be a CPU tensor");
  TORCH_CHECK(t.is_contiguous(), name, " must be contiguous");
  TORCH_CHECK(t.scalar_type() == like.scalar_type(), name, " has the wrong dtype");
}

}  // namespace

// im, h: [S, B, H] time-major; h0: [B, H]. Returns ht [S*B, H] and stats [S*B, 5].
std::vector<torch::Tensor> gate_forward(torch::Tensor im, torch::Tensor h, torch::Tensor h0,
                                        double eps) {
  check(im, "im", h), check(h, "h", h), check(h0, "h0", h);
  const int64_t S = h.size(0), B = h.size(1), H = h.size(2);
  auto ht = torch::empty({S * B, H}, h.options());
  auto stats = torch::empty({S * B, 5}, h.options());
  AT_DISPATCH_FLOATING_TYPES(h.scalar_type(), "gate_forward", [&] {
    forward_kernel<scalar_t>(im.data_ptr<scalar_t>(), h.data_ptr<scalar_t>(),
                             h0.data_ptr<scalar_t>(), ht.data_ptr<scalar_t>(),
                             stats.data_ptr<scalar_t>(), S, B, H, static_cast<scalar_t>(eps));
  });
  return {ht, stats};
}

// z: [N, H]. Returns z * g_co.
torch::Tensor gate_scale(torch::Tensor z, torch::Tensor stats) {
  check(z, "z", z), check(stats, "stats", z);
  auto y = torch::empty_like(z);
  AT_DISPATCH_FLOATING_TYPES(z.scalar_type(), "gate_scale", [&] {
    scale_kernel<scalar_t>(z.data_ptr<scalar_t>(), stats.data_ptr<scalar_t>(),
                           y.data_ptr<scalar_t>(), z.size(0), z.size(1));
  });
  return y;
}

// gy: [S, B, H], any strides. Returns dL/dz = gy * g_co [S*B, H] and gy . z [S*B].
std::vector<torch::Tensor> gate_scale_backward(torch::Tensor gy, torch::Tensor z,
                                               torch::Tensor stats) {
  TORCH_CHECK(gy.device().is_cpu() && gy.scalar_type() == z.scalar_type() && gy.dim() == 3,
              "gy must be a [S, B, H] CPU tensor of z's dtype");
  check(z, "z", z), check(stats, "stats", z);
  const int64_t S = gy.size(0), B = gy.size(1), H = gy.size(2);
  auto gz = torch::empty_like(z);
  auto s = torch::empty({S * B}, z.options());
  AT_DISPATCH_FLOATING_TYPES(z.scalar_type(), "gate_scale_backward", [&] {
    scale_backward_kernel<scalar_t>(gy.data_ptr<scalar_t>(), gy.stride(0), gy.stride(1),
                                    gy.stride(2), z.data_ptr<scalar_t>(),
                                    stats.data_ptr<scalar_t>(), gz.data_ptr<scalar_t>(),
                                    s.data_ptr<scalar_t>(), S, B, H);
  });
  return {gz, s};
}

// g_ht: [S*B, H] = dL/dht; s_co0: [S*B] = gy . z. Returns dL/dim and dL/dh [S, B, H] (the
// latter without its W2^T gz term) and dL/dh0 [B, H].
std::vector<torch::Tensor> gate_backward(torch::Tensor g_ht, torch::Tensor s_co0,
                                         torch::Tensor im, torch::Tensor h, torch::Tensor h0,
                                         torch::Tensor stats, double eps) {
  check(g_ht, "g_ht", h), check(s_co0, "s_co0", h), check(im, "im", h);
  check(h, "h", h), check(h0, "h0", h), check(stats, "stats", h);
  const int64_t S = h.size(0), B = h.size(1), H = h.size(2);
  auto gim = torch::empty_like(im), gh = torch::empty_like(h), gh0 = torch::empty_like(h0);
  AT_DISPATCH_FLOATING_TYPES(h.scalar_type(), "gate_backward", [&] {
    backward_kernel<scalar_t>(g_ht.data_ptr<scalar_t>(), s_co0.data_ptr<scalar_t>(),
                              im.data_ptr<scalar_t>(), h.data_ptr<scalar_t>(),
                              h0.data_ptr<scalar_t>(), stats.data_ptr<scalar_t>(),
                              gim.data_ptr<scalar_t>(), gh.data_ptr<scalar_t>(),
                              gh0.data_ptr<scalar_t>(), S, B, H, static_cast<scalar_t>(eps));
  });
  return {gim, gh, gh0};
}

PYBIND11_MODULE(TORCH_EXTENSION_NAME, m) {
  m.def("gate_forward", &gate_forward, "CGLSTM cosine gates and ht, forward (CPU)");
  m.def("gate_scale", &gate_scale, "z * g_co (CPU)");
  m.def("gate_scale_backward", &gate_scale_backward, "dL/dz of z * g_co, and gy . z (CPU)");
  m.def("gate_backward", &gate_backward, "CGLSTM cosine gates, backward (CPU)");
}
