#include "nn/critic_ensemble.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"

namespace edac::nn {

template <class T>
CriticEnsemble<T>::CriticEnsemble(int num_members_, int obs_dim_, int act_dim_, const std::vector<int>& hidden)
    : num_members(num_members_), obs_dim(obs_dim_), act_dim(act_dim_) {
  require(num_members >= 1, "num_critics must be at least 1 (got " + std::to_string(num_members) + ")");
  require(obs_dim >= 1 && act_dim >= 1, "critic: observation and action dimensions must be at least 1");
  require(!hidden.empty(), "critic: at least one hidden layer is needed");
  std::vector<int> sizes{obs_dim + act_dim};
  sizes.insert(sizes.end(), hidden.begin(), hidden.end());
  sizes.push_back(1);
  shape = MlpShape(sizes);
  params.assign(static_cast<std::size_t>(num_members) * shape.num_params, T(0));
}

template <class T>
void init_critic_official(CriticEnsemble<T>& critics, Rng& rng) {
  const MlpShape& s = critics.shape;
  for (int m = 0; m < critics.num_members; ++m) {
    T* p = critics.member(m);
    for (int l = 0; l < s.num_layers(); ++l) {
      const int in = s.sizes[l], out = s.sizes[l + 1];
      const bool last = l == s.num_hidden();
      const double bound = last ? 3e-3 : 1.0 / std::sqrt(static_cast<double>(in));
      T* W = p + s.weight_offset[l];
      for (std::size_t i = 0; i < static_cast<std::size_t>(in) * out; ++i) W[i] = T(rng.uniform(-bound, bound));
      T* b = p + s.bias_offset[l];
      for (int j = 0; j < out; ++j) b[j] = last ? T(rng.uniform(-bound, bound)) : T(0.1);
    }
  }
}

namespace {

// W (stored [in][out]) as a gain-scaled semi-orthogonal matrix: modified Gram-Schmidt on the
// columns of a tall Gaussian matrix gives the QR's Q with a positive diagonal of R.
template <class T>
void orthogonal_weight(int in, int out, double gain, Rng& rng, T* W) {
  const int rows = std::max(in, out), cols = std::min(in, out);
  // PyTorch draws the (out, in) matrix row-major, transposing it when out < in.
  std::vector<double> M(static_cast<std::size_t>(rows) * cols);
  std::vector<double> drawn(static_cast<std::size_t>(out) * in);
  for (auto& x : drawn) x = rng.normal();
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      M[static_cast<std::size_t>(r) * cols + c] =
          out >= in ? drawn[static_cast<std::size_t>(r) * in + c] : drawn[static_cast<std::size_t>(c) * in + r];
  for (int c = 0; c < cols; ++c) {
    for (int p = 0; p < c; ++p) {
      double dot = 0;
      for (int r = 0; r < rows; ++r) dot += M[static_cast<std::size_t>(r) * cols + c] * M[static_cast<std::size_t>(r) * cols + p];
      for (int r = 0; r < rows; ++r) M[static_cast<std::size_t>(r) * cols + c] -= dot * M[static_cast<std::size_t>(r) * cols + p];
    }
    double norm = 0;
    for (int r = 0; r < rows; ++r) norm += M[static_cast<std::size_t>(r) * cols + c] * M[static_cast<std::size_t>(r) * cols + c];
    norm = std::sqrt(norm);
    for (int r = 0; r < rows; ++r) M[static_cast<std::size_t>(r) * cols + c] /= norm;
  }
  // Torch's (out, in) entry (j, i) is M[j][i] when out >= in, else M[i][j]; ours is W[i][j].
  for (int i = 0; i < in; ++i)
    for (int j = 0; j < out; ++j) {
      const double q = out >= in ? M[static_cast<std::size_t>(j) * cols + i] : M[static_cast<std::size_t>(i) * cols + j];
      W[static_cast<std::size_t>(i) * out + j] = T(gain * q);
    }
}

}  // namespace

template <class T>
void init_critic_orthogonal(CriticEnsemble<T>& critics, Rng& rng) {
  const MlpShape& s = critics.shape;
  for (int m = 0; m < critics.num_members; ++m) {
    T* p = critics.member(m);
    for (int l = 0; l < s.num_layers(); ++l) {
      const int in = s.sizes[l], out = s.sizes[l + 1];
      const double gain = l == s.num_hidden() ? 1e-2 : std::sqrt(2.0);
      orthogonal_weight(in, out, gain, rng, p + s.weight_offset[l]);
      std::fill(p + s.bias_offset[l], p + s.bias_offset[l] + out, T(0));
    }
  }
}

template <class T>
T gradient_diversity_loss(int N, int B, int A, const T* const* g, T eps, T* const* r, T* mean_cosine, T* scratch) {
  require(N >= 2, "the diversity loss needs at least 2 critics");
  const T pair_scale = T(1) / (T(B) * T(N - 1));
  T* unit = scratch;                                     // N × A: ĝ of one sample
  T* norm = unit + static_cast<std::size_t>(N) * A;      // N
  T* sum = norm + N;                                     // A: Σ_i ĝ_i
  T total = 0;
  for (int b = 0; b < B; ++b) {
    std::fill(sum, sum + A, T(0));
    T self = 0;
    for (int i = 0; i < N; ++i) {
      const T* gi = g[i] + static_cast<std::size_t>(b) * A;
      T sq = 0;
      for (int k = 0; k < A; ++k) sq += gi[k] * gi[k];
      norm[i] = std::sqrt(sq);
      const T inv = T(1) / (norm[i] + eps);
      T unit_sq = 0;
      for (int k = 0; k < A; ++k) {
        const T u = gi[k] * inv;
        unit[static_cast<std::size_t>(i) * A + k] = u;
        sum[k] += u;
        unit_sq += u * u;
      }
      self += unit_sq;
    }
    T sum_sq = 0;
    for (int k = 0; k < A; ++k) sum_sq += sum[k] * sum[k];
    total += sum_sq - self;  // Σ_{i≠j} ĝ_i·ĝ_j
    if (!r) continue;
    for (int i = 0; i < N; ++i) {
      const T* ui = unit + static_cast<std::size_t>(i) * A;
      T* ri = r[i] + static_cast<std::size_t>(b) * A;
      // c_i = ∂L/∂ĝ_i = 2(Σ_j ĝ_j − ĝ_i) / (B(N−1)), then through ĝ = g/(‖g‖+eps):
      // r_i = c_i/(‖g_i‖+eps) − ĝ_i (ĝ_i·c_i)/‖g_i‖  (the second term is 0 when g_i = 0).
      T dot = 0;
      for (int k = 0; k < A; ++k) dot += ui[k] * T(2) * (sum[k] - ui[k]) * pair_scale;
      const T inv = T(1) / (norm[i] + eps);
      const T radial = norm[i] > T(0) ? dot / norm[i] : T(0);
      for (int k = 0; k < A; ++k) ri[k] = T(2) * (sum[k] - ui[k]) * pair_scale * inv - ui[k] * radial;
    }
  }
  const T loss = total * pair_scale;
  if (mean_cosine) *mean_cosine = loss / T(N);
  return loss;
}

template <class T>
void critic_member_gradients(const CriticEnsemble<T>& critics, const T* member_params, int B, const T* x,
                             const T* e, T eta, const T* r, const T* const* hidden, const T* const* delta,
                             T* const* tangent, T* left_scratch, T* grads) {
  const MlpShape& s = critics.shape;
  const int L = s.num_hidden();
  const int obs = critics.obs_dim, A = critics.act_dim, in = s.in();
  const bool diversity = eta != T(0);
  // A row block at a time: its tangents, then its share of every layer's gradient, while they
  // are in cache (docs/performance.md#row-blocks).
  for (int r0 = 0; r0 < B; r0 += kMlpRowBlock) {
    const int rows = std::min(kMlpRowBlock, B - r0);
    const std::size_t first = static_cast<std::size_t>(r0);
    if (diversity) mlp_tangent_forward_rows(s, member_params, r0, rows, r, A, obs, A, hidden, tangent);

    // Layer 0: left = diag(e)·x + eta·[0; r].
    T* left0 = left_scratch + first * in;
    for (int b = 0; b < rows; ++b) {
      const std::size_t row = first + b;
      const T* xb = x + row * in;
      T* lb = left0 + static_cast<std::size_t>(b) * in;
      for (int k = 0; k < in; ++k) lb[k] = e[row] * xb[k];
      if (diversity)
        for (int k = 0; k < A; ++k) lb[obs + k] += eta * r[row * A + k];
    }
    dense_weight_gradient(rows, in, s.width(0), left0, in, delta[0] + first * s.width(0), e + first,
                          grads + s.weight_offset[0], grads + s.bias_offset[0]);

    // Layers 1..L: left = diag(e)·H_{l−1} + eta·Ḣ_{l−1}, written over the tangent buffer
    // (the block's tangents are all computed, so each is read before it is overwritten).
    for (int l = 1; l <= L; ++l) {
      const int w = s.width(l - 1);
      const T* h = hidden[l - 1] + first * w;
      T* left = tangent[l - 1] + first * w;
      for (int b = 0; b < rows; ++b) {
        const T eb = e[first + b];
        const std::size_t row = static_cast<std::size_t>(b) * w;
        if (diversity) {
          for (int k = 0; k < w; ++k) left[row + k] = eb * h[row + k] + eta * left[row + k];
        } else {
          for (int k = 0; k < w; ++k) left[row + k] = eb * h[row + k];
        }
      }
      // The output layer's seed-1 delta is 1 for every row (delta == nullptr).
      const int out = s.sizes[l + 1];
      const T* d = l == L ? nullptr : delta[l] + first * out;
      dense_weight_gradient(rows, w, out, left, w, d, e + first, grads + s.weight_offset[l], grads + s.bias_offset[l]);
    }
  }
}

#define EDAC_INSTANTIATE_CRITIC(T)                                                                              \
  template struct CriticEnsemble<T>;                                                                            \
  template void init_critic_official<T>(CriticEnsemble<T>&, Rng&);                                              \
  template void init_critic_orthogonal<T>(CriticEnsemble<T>&, Rng&);                                            \
  template T gradient_diversity_loss<T>(int, int, int, const T* const*, T, T* const*, T*, T*);                   \
  template void critic_member_gradients<T>(const CriticEnsemble<T>&, const T*, int, const T*, const T*, T, const T*, \
                                           const T* const*, const T* const*, T* const*, T*, T*);
EDAC_INSTANTIATE_CRITIC(float)
EDAC_INSTANTIATE_CRITIC(double)

}  // namespace edac::nn
