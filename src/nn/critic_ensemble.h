// An ensemble of N independent critics Q_i(s, a), each a ReLU MLP on concat(s, a) with a
// scalar output. Parameters of all members are one contiguous block [N][P], so optimiser
// steps and target updates are long vector loops and members can be split across threads.
//
// Besides the MLP kernels (nn/mlp.h), this module owns the math of EDAC's ensemble
// gradient-diversity term: the cosine loss on the members' action gradients with its
// adjoint, and the exact weight gradient of TD loss plus diversity term through the
// seed-1 deltas and a forward-mode tangent pass (docs/performance.md#the-edac-diversity-gradient).
#pragma once
#include "core/aligned.h"
#include "core/rng.h"
#include "nn/mlp.h"

namespace edac::nn {

template <class T>
struct CriticEnsemble {
  int num_members = 0;
  int obs_dim = 0;
  int act_dim = 0;
  MlpShape shape;  // {obs_dim + act_dim, hidden..., 1}
  AlignedVector<T> params;

  CriticEnsemble() = default;
  CriticEnsemble(int num_members, int obs_dim, int act_dim, const std::vector<int>& hidden);
  std::size_t member_size() const { return shape.num_params; }
  T* member(int i) { return params.data() + static_cast<std::size_t>(i) * member_size(); }
  const T* member(int i) const { return params.data() + static_cast<std::size_t>(i) * member_size(); }
};

// Initialisation as the official EDAC code: for each member, hidden weights stored
// (in, out) get U(±1/√in) (rlkit fanin_init), hidden biases 0.1, the output layer's weight
// and bias U(±3e-3).
template <class T>
void init_critic_official(CriticEnsemble<T>& critics, Rng& rng);

// Orthogonal initialisation (CORL's CQL critics, `orthogonal_init: true`), as
// torch.nn.init.orthogonal_ does it: each weight, seen as PyTorch's (out, in) matrix, is the
// Q of a Gaussian matrix's QR (signs fixed so R has a positive diagonal), times the gain:
// √2 for hidden layers, 1e-2 for the output layer. Biases 0.
template <class T>
void init_critic_orthogonal(CriticEnsemble<T>& critics, Rng& rng);

// EDAC's diversity loss over the N members' action gradients g_i (each B × A):
//   ĝ = g / (‖g‖ + eps),  L = (1/B) Σ_b (1/(N−1)) Σ_{i≠j} ĝ_ib · ĝ_jb
// computed as ‖Σ_i ĝ_i‖² − Σ_i ‖ĝ_i‖² per sample (exact, O(N·A)). Requires N ≥ 2.
// If r is not null, writes r_i = ∂L/∂g_i. Returns L; *mean_cosine (if not null) receives
// the mean cosine similarity over samples and ordered pairs, L / N. `scratch` holds
// diversity_scratch_size(N, A) values (the caller's workspace, so a step allocates nothing).
inline std::size_t diversity_scratch_size(int N, int A) {
  return static_cast<std::size_t>(N) * A + static_cast<std::size_t>(N) + static_cast<std::size_t>(A);
}
template <class T>
T gradient_diversity_loss(int N, int B, int A, const T* const* g, T eps, T* const* r, T* mean_cosine, T* scratch);

// Accumulates into `grads` the weight gradient of one member for
//   Σ_b e_b · Q(x_b)  +  eta · Σ_b r_b · ∂Q(x_b)/∂a_b
// (the first term is the TD loss when e_b = ∂L_TD/∂Q_b). `hidden` and `delta` are the
// member's forward activations and seed-1 deltas at x (B rows of concat(s, a)). With ReLU
// the diversity part is a forward-mode tangent started from [0; r]; per layer
//   dW_l = (diag(e) H_{l−1} + eta Ḣ_{l−1})ᵀ Δ_l,   db_l = Σ_b e_b Δ_l[b]
// (biases get exactly nothing from the diversity term). `tangent` (hidden-layer buffers)
// and `left_scratch` (B × (obs+act)) are overwritten. r may be null when eta == 0.
template <class T>
void critic_member_gradients(const CriticEnsemble<T>& critics, const T* member_params, int B, const T* x,
                             const T* e, T eta, const T* r, const T* const* hidden, const T* const* delta,
                             T* const* tangent, T* left_scratch, T* grads);

}  // namespace edac::nn
