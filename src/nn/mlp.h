// Kernels of a ReLU multilayer perceptron, written out per layer: forward, the reverse chain
// of deltas, the input gradient, the forward-mode tangent (used by EDAC's double backward)
// and the weight gradients. No autograd: callers compose these in the order their math needs.
//
// Templated on the scalar: float for training, double for the gradient checks.
// Shapes are checked where a network is built; these kernels trust their arguments.
#pragma once
#include <cstddef>
#include <vector>

#include "core/aligned.h"

namespace edac::nn {

// Rows per block of a large batch (CQL's B(1 + 3n) rows, EDAC at B = 2048): a block's
// activations and deltas of every layer stay in the core's L2 cache between the passes that
// write and read them, instead of every pass streaming the whole batch through memory
// (docs/performance.md#row-blocks). A batch of at most this many rows is one block.
constexpr int kMlpRowBlock = 256;

// sizes = {in, h1, ..., hL, out}. Layer l maps sizes[l] -> sizes[l+1]; every layer but the
// last applies ReLU. Parameters of layer l, contiguous: W_l stored [in][out] row-major
// (rows are input features, so y = x · W + b, as the official EDAC code stores ensemble
// weights), then b_l [out].
struct MlpShape {
  std::vector<int> sizes;
  std::vector<std::size_t> weight_offset;
  std::vector<std::size_t> bias_offset;
  std::size_t num_params = 0;

  MlpShape() = default;
  explicit MlpShape(std::vector<int> layer_sizes);
  int num_layers() const { return static_cast<int>(sizes.size()) - 1; }
  int num_hidden() const { return num_layers() - 1; }
  int in() const { return sizes.front(); }
  int out() const { return sizes.back(); }
  int width(int hidden_layer) const { return sizes[hidden_layer + 1]; }
  // Floats needed to hold one B-row activation of every hidden layer.
  std::size_t hidden_floats(int rows) const;
  // Multiply-adds of one forward pass for one row.
  double macs_per_row() const;
};

// Per-hidden-layer buffers for `rows` rows: layer(l) is rows × width(l), contiguous.
template <class T>
class LayerBuffers {
 public:
  LayerBuffers() = default;
  LayerBuffers(const MlpShape& shape, int rows);
  T* layer(int l) { return ptrs_[l]; }
  const T* layer(int l) const { return ptrs_[l]; }
  T* const* layers() { return ptrs_.data(); }
  const T* const* layers() const { return ptrs_.data(); }
  int rows() const { return rows_; }

 private:
  AlignedVector<T> storage_;
  std::vector<T*> ptrs_;
  int rows_ = 0;
};

// y = x · W + b for B rows (x has leading dimension ldx, y is B × out), with ReLU if asked.
template <class T>
void dense_forward(int B, int in, int out, const T* x, int ldx, const T* W, const T* b, T* y, bool relu);

// Forward. hidden[l] receives relu(z_l) (B × width(l)); out receives B × shape.out().
template <class T>
void mlp_forward(const MlpShape& shape, const T* params, int B, const T* x, int ldx, T* const* hidden, T* out);

// Reverse chain: delta[l] = ∂(Σ_b seed_b · y_b)/∂z_l for every hidden layer (B × width(l)).
// For out == 1, seed is one scalar per row (nullptr: 1 for every row, the "seed-1" chain);
// otherwise seed is B × out. Masks are read from the stored activations (relu'(z) = [h > 0]).
template <class T>
void mlp_backward_deltas(const MlpShape& shape, const T* params, int B, const T* const* hidden, const T* seed,
                         T* const* delta);

// mlp_backward_deltas, then mlp_weight_gradients with the same seed (accumulated into grads),
// in row blocks: each block's weight-gradient share is taken while its deltas are in cache.
// For a batch of more than one block the gradient's sums run in another order.
template <class T>
void mlp_backward(const MlpShape& shape, const T* params, int B, const T* x, int ldx, const T* const* hidden,
                  const T* seed, T* const* delta, T* grads);

// Gradient with respect to input columns [col, col + count): dx = delta[0] · W_0[col:col+count, :]ᵀ.
template <class T>
void mlp_input_gradient(const MlpShape& shape, const T* params, int B, const T* delta0, int col, int count, T* dx,
                        int lddx);

// Forward-mode tangent with the masks of the stored activations, started from an input
// tangent that is zero except on columns [col, col + count), given there by `dx`:
// tangent[l] = mask_l ⊙ (tangent[l-1] · W_l), tangent[-1] = dx placed on those columns.
template <class T>
void mlp_tangent_forward(const MlpShape& shape, const T* params, int B, const T* dx, int lddx, int col, int count,
                         const T* const* hidden, T* const* tangent);

// mlp_tangent_forward for rows [r0, r0 + rows) of full-batch dx, hidden and tangent buffers.
template <class T>
void mlp_tangent_forward_rows(const MlpShape& shape, const T* params, int r0, int rows, const T* dx, int lddx, int col,
                              int count, const T* const* hidden, T* const* tangent);

// Accumulates one layer's gradients: dW += leftᵀ · delta; db += Σ_b bias_scale_b · delta_b
// (bias_scale nullptr: 1). delta nullptr (only for out == 1) means 1 for every row.
template <class T>
void dense_weight_gradient(int B, int in, int out, const T* left, int ldl, const T* delta, const T* bias_scale, T* dW,
                           T* db);

// Ordinary backward of Σ_b <seed_b, y_b> for the weights: deltas must come from
// mlp_backward_deltas with the same seed. Accumulates into grads (shape.num_params).
template <class T>
void mlp_weight_gradients(const MlpShape& shape, int B, const T* x, int ldx, const T* const* hidden,
                          const T* const* delta, const T* seed, T* grads);

}  // namespace edac::nn
