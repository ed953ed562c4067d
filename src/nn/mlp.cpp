#include "nn/mlp.h"

#include <algorithm>
#include <array>

#include "core/error.h"
#include "nn/gemm.h"

namespace edac::nn {

MlpShape::MlpShape(std::vector<int> layer_sizes) : sizes(std::move(layer_sizes)) {
  require(sizes.size() >= 2, "an MLP needs an input and an output size");
  for (int s : sizes) require(s >= 1, "every MLP layer size must be at least 1 (got " + std::to_string(s) + ")");
  for (int l = 0; l < num_layers(); ++l) {
    weight_offset.push_back(num_params);
    num_params += static_cast<std::size_t>(sizes[l]) * sizes[l + 1];
    bias_offset.push_back(num_params);
    num_params += sizes[l + 1];
  }
}

std::size_t MlpShape::hidden_floats(int rows) const {
  std::size_t n = 0;
  for (int l = 0; l < num_hidden(); ++l) n += static_cast<std::size_t>(rows) * width(l);
  return n;
}

double MlpShape::macs_per_row() const {
  double m = 0;
  for (int l = 0; l < num_layers(); ++l) m += static_cast<double>(sizes[l]) * sizes[l + 1];
  return m;
}

template <class T>
LayerBuffers<T>::LayerBuffers(const MlpShape& shape, int rows) : rows_(rows) {
  // Each layer starts on a 64-byte boundary so kernels see fixed alignment.
  std::vector<std::size_t> offsets;
  std::size_t total = 0;
  for (int l = 0; l < shape.num_hidden(); ++l) {
    offsets.push_back(total);
    const std::size_t n = static_cast<std::size_t>(rows) * shape.width(l);
    total += (n + 15) / 16 * 16;
  }
  storage_.assign(total, T(0));
  for (std::size_t off : offsets) ptrs_.push_back(storage_.data() + off);
}

namespace {

// Bias and ReLU (or bias alone) over a freshly computed B × out block.
template <class T>
void add_bias(int B, int out, const T* b, T* y, bool relu) {
  for (int r = 0; r < B; ++r) {
    T* yr = y + static_cast<std::size_t>(r) * out;
    if (relu) {
      for (int j = 0; j < out; ++j) {
        const T v = yr[j] + b[j];
        yr[j] = v > T(0) ? v : T(0);
      }
    } else {
      for (int j = 0; j < out; ++j) yr[j] += b[j];
    }
  }
}

template <class T>
void apply_mask(std::size_t n, const T* h, T* d) {
  for (std::size_t i = 0; i < n; ++i) d[i] = h[i] > T(0) ? d[i] : T(0);
}

// One-column output layers are GEMVs: a library GEMM call costs more than their arithmetic.
template <class T>
void dense_gemv(int B, int in, const T* x, int ldx, const T* W, const T* b, T* y, bool relu) {
  for (int r = 0; r < B; ++r) {
    const T* xr = x + static_cast<std::size_t>(r) * ldx;
    T acc = 0;
    for (int k = 0; k < in; ++k) acc += xr[k] * W[k];
    acc += b[0];
    y[r] = relu && acc < 0 ? T(0) : acc;
  }
}

// Layer l's weights as the B operand of its GEMMs over every row block: op(B) = W for the
// forward, Wᵀ for the deltas. The first kSharedSlots layers are shared (rounded once in bf16,
// in slot l); a deeper layer's GEMMs round them each time.
template <class T>
struct LayerWeights {
  const T* W = nullptr;
  int in = 0, out = 0;
  bool transposed = false, shared = false;
  SharedB<T> b;
};

template <class T>
LayerWeights<T> layer_weights(const MlpShape& shape, const T* params, int l, bool transposed) {
  LayerWeights<T> w{params + shape.weight_offset[l], shape.sizes[l], shape.sizes[l + 1], transposed, false, {}};
  w.shared = w.out > 1 && l < kSharedSlots;
  if (w.shared) w.b = share_b(l, transposed, transposed ? w.out : w.in, transposed ? w.in : w.out, w.W, w.out);
  return w;
}

// C (rows × op(W)'s columns) = A · op(W) [+ beta · C].
template <class T>
void multiply(const LayerWeights<T>& w, int rows, const T* A, int lda, T beta, T* C, int ldc) {
  const int K = w.transposed ? w.out : w.in, N = w.transposed ? w.in : w.out;
  if (w.shared)
    gemm(false, rows, N, K, T(1), A, lda, w.b, beta, C, ldc);
  else
    gemm(false, w.transposed, rows, N, K, T(1), A, lda, w.W, w.out, beta, C, ldc);
}

}  // namespace

template <class T>
void dense_forward(int B, int in, int out, const T* x, int ldx, const T* W, const T* b, T* y, bool relu) {
  if (out == 1) {
    dense_gemv(B, in, x, ldx, W, b, y, relu);
    return;
  }
  // GEMM into y, then bias and ReLU in one pass over it.
  gemm(false, false, B, out, in, T(1), x, ldx, W, out, T(0), y, out);
  add_bias(B, out, b, y, relu);
}

template <class T>
void mlp_forward(const MlpShape& shape, const T* params, int B, const T* x, int ldx, T* const* hidden, T* out) {
  const int L = shape.num_hidden();
  std::array<LayerWeights<T>, kSharedSlots> shared;
  for (int l = 0; l <= L && l < kSharedSlots; ++l) shared[static_cast<std::size_t>(l)] = layer_weights(shape, params, l, false);
  // Every layer of one row block, then the next block.
  for (int r0 = 0; r0 < B; r0 += kMlpRowBlock) {
    const int rows = std::min(kMlpRowBlock, B - r0);
    const T* input = x + static_cast<std::size_t>(r0) * ldx;
    int ld = ldx;
    for (int l = 0; l <= L; ++l) {
      const LayerWeights<T> w = l < kSharedSlots ? shared[static_cast<std::size_t>(l)] : layer_weights(shape, params, l, false);
      const int width = shape.sizes[l + 1];
      const bool relu = l < L;
      T* y = (relu ? hidden[l] : out) + static_cast<std::size_t>(r0) * width;
      const T* bias = params + shape.bias_offset[l];
      if (width == 1) {
        dense_gemv(rows, w.in, input, ld, w.W, bias, y, relu);
      } else {
        multiply(w, rows, input, ld, T(0), y, width);
        add_bias(rows, width, bias, y, relu);
      }
      input = y;
      ld = width;
    }
  }
}

namespace {

// Layer l's weights for the deltas (op(W) = Wᵀ): shared for the first kSharedSlots layers.
template <class T>
using SharedLayers = std::array<LayerWeights<T>, kSharedSlots>;

template <class T>
SharedLayers<T> share_transposed(const MlpShape& shape, const T* params) {
  SharedLayers<T> shared;
  for (int l = 1; l <= shape.num_hidden() && l < kSharedSlots; ++l)
    shared[static_cast<std::size_t>(l)] = layer_weights(shape, params, l, true);
  return shared;
}

template <class T>
LayerWeights<T> transposed_layer(const MlpShape& shape, const T* params, const SharedLayers<T>& shared, int l) {
  return l < kSharedSlots ? shared[static_cast<std::size_t>(l)] : layer_weights(shape, params, l, true);
}

// mlp_backward_deltas for rows [r0, r0 + rows).
template <class T>
void block_deltas(const MlpShape& shape, const T* params, const SharedLayers<T>& shared, int r0, int rows,
                  const T* const* hidden, const T* seed, T* const* delta) {
  const int L = shape.num_hidden(), out = shape.out(), top = shape.width(L - 1);
  const std::size_t first = static_cast<std::size_t>(r0);
  T* d = delta[L - 1] + first * top;
  const T* h = hidden[L - 1] + first * top;
  if (out == 1) {
    const T* W_out = params + shape.weight_offset[L];
    for (int r = 0; r < rows; ++r) {
      const T s = seed ? seed[first + r] : T(1);
      const T* hr = h + static_cast<std::size_t>(r) * top;
      T* dr = d + static_cast<std::size_t>(r) * top;
      for (int k = 0; k < top; ++k) dr[k] = hr[k] > T(0) ? s * W_out[k] : T(0);
    }
  } else {
    multiply(transposed_layer(shape, params, shared, L), rows, seed + first * out, out, T(0), d, top);
    apply_mask(static_cast<std::size_t>(rows) * top, h, d);
  }
  for (int l = L - 2; l >= 0; --l) {
    const int w = shape.width(l), w_up = shape.width(l + 1);
    T* dl = delta[l] + first * w;
    multiply(transposed_layer(shape, params, shared, l + 1), rows, delta[l + 1] + first * w_up, w_up, T(0), dl, w);
    apply_mask(static_cast<std::size_t>(rows) * w, hidden[l] + first * w, dl);
  }
}

// mlp_weight_gradients for rows [r0, r0 + rows), accumulated into grads.
template <class T>
void block_weight_gradients(const MlpShape& shape, int r0, int rows, const T* x, int ldx, const T* const* hidden,
                            const T* const* delta, const T* seed, T* grads) {
  const int L = shape.num_hidden();
  const std::size_t first = static_cast<std::size_t>(r0);
  for (int l = 0; l <= L; ++l) {
    const int ldl = l == 0 ? ldx : shape.width(l - 1);
    const T* left = (l == 0 ? x : hidden[l - 1]) + first * ldl;
    const T* d = l == L ? (seed ? seed + first * shape.out() : nullptr) : delta[l] + first * shape.width(l);
    dense_weight_gradient(rows, shape.sizes[l], shape.sizes[l + 1], left, ldl, d, static_cast<const T*>(nullptr),
                          grads + shape.weight_offset[l], grads + shape.bias_offset[l]);
  }
}

}  // namespace

template <class T>
void mlp_backward_deltas(const MlpShape& shape, const T* params, int B, const T* const* hidden, const T* seed,
                         T* const* delta) {
  const SharedLayers<T> shared = share_transposed(shape, params);
  for (int r0 = 0; r0 < B; r0 += kMlpRowBlock) block_deltas(shape, params, shared, r0, std::min(kMlpRowBlock, B - r0), hidden, seed, delta);
}

template <class T>
void mlp_backward(const MlpShape& shape, const T* params, int B, const T* x, int ldx, const T* const* hidden,
                  const T* seed, T* const* delta, T* grads) {
  const SharedLayers<T> shared = share_transposed(shape, params);
  // Each block's deltas, then its share of the weight gradients while they are in cache.
  for (int r0 = 0; r0 < B; r0 += kMlpRowBlock) {
    const int rows = std::min(kMlpRowBlock, B - r0);
    block_deltas(shape, params, shared, r0, rows, hidden, seed, delta);
    block_weight_gradients(shape, r0, rows, x, ldx, hidden, delta, seed, grads);
  }
}

template <class T>
void mlp_input_gradient(const MlpShape& shape, const T* params, int B, const T* delta0, int col, int count, T* dx,
                        int lddx) {
  const int w = shape.width(0);
  const T* W_cols = params + shape.weight_offset[0] + static_cast<std::size_t>(col) * w;
  gemm(false, true, B, count, w, T(1), delta0, w, W_cols, w, T(0), dx, lddx);
}

template <class T>
void mlp_tangent_forward_rows(const MlpShape& shape, const T* params, int r0, int rows, const T* dx, int lddx, int col,
                              int count, const T* const* hidden, T* const* tangent) {
  const int L = shape.num_hidden();
  const std::size_t first = static_cast<std::size_t>(r0);
  const int w0 = shape.width(0);
  const T* W_cols = params + shape.weight_offset[0] + static_cast<std::size_t>(col) * w0;
  T* t0 = tangent[0] + first * w0;
  gemm(false, false, rows, w0, count, T(1), dx + first * lddx, lddx, W_cols, w0, T(0), t0, w0);
  apply_mask(static_cast<std::size_t>(rows) * w0, hidden[0] + first * w0, t0);
  for (int l = 1; l < L; ++l) {
    const int w_in = shape.width(l - 1), w = shape.width(l);
    T* tl = tangent[l] + first * w;
    gemm(false, false, rows, w, w_in, T(1), tangent[l - 1] + first * w_in, w_in, params + shape.weight_offset[l], w,
         T(0), tl, w);
    apply_mask(static_cast<std::size_t>(rows) * w, hidden[l] + first * w, tl);
  }
}

template <class T>
void mlp_tangent_forward(const MlpShape& shape, const T* params, int B, const T* dx, int lddx, int col, int count,
                         const T* const* hidden, T* const* tangent) {
  mlp_tangent_forward_rows(shape, params, 0, B, dx, lddx, col, count, hidden, tangent);
}

template <class T>
void dense_weight_gradient(int B, int in, int out, const T* left, int ldl, const T* delta, const T* bias_scale, T* dW,
                           T* db) {
  if (out == 1) {
    T bias_sum = 0;
    for (int r = 0; r < B; ++r) {
      const T d = delta ? delta[r] : T(1);
      const T* lr = left + static_cast<std::size_t>(r) * ldl;
      for (int k = 0; k < in; ++k) dW[k] += lr[k] * d;
      bias_sum += (bias_scale ? bias_scale[r] : T(1)) * d;
    }
    db[0] += bias_sum;
    return;
  }
  gemm(true, false, in, out, B, T(1), left, ldl, delta, out, T(1), dW, out);
  for (int r = 0; r < B; ++r) {
    const T s = bias_scale ? bias_scale[r] : T(1);
    const T* dr = delta + static_cast<std::size_t>(r) * out;
    for (int j = 0; j < out; ++j) db[j] += s * dr[j];
  }
}

template <class T>
void mlp_weight_gradients(const MlpShape& shape, int B, const T* x, int ldx, const T* const* hidden,
                          const T* const* delta, const T* seed, T* grads) {
  block_weight_gradients(shape, 0, B, x, ldx, hidden, delta, seed, grads);
}

#define EDAC_INSTANTIATE_MLP(T)                                                                                   \
  template class LayerBuffers<T>;                                                                                 \
  template void dense_forward<T>(int, int, int, const T*, int, const T*, const T*, T*, bool);                      \
  template void mlp_forward<T>(const MlpShape&, const T*, int, const T*, int, T* const*, T*);                      \
  template void mlp_backward_deltas<T>(const MlpShape&, const T*, int, const T* const*, const T*, T* const*);       \
  template void mlp_backward<T>(const MlpShape&, const T*, int, const T*, int, const T* const*, const T*, T* const*,  \
                                T*);                                                                              \
  template void mlp_input_gradient<T>(const MlpShape&, const T*, int, const T*, int, int, T*, int);                \
  template void mlp_tangent_forward<T>(const MlpShape&, const T*, int, const T*, int, int, int, const T* const*,   \
                                       T* const*);                                                                \
  template void mlp_tangent_forward_rows<T>(const MlpShape&, const T*, int, int, const T*, int, int, int,         \
                                            const T* const*, T* const*);                                          \
  template void dense_weight_gradient<T>(int, int, int, const T*, int, const T*, const T*, T*, T*);                \
  template void mlp_weight_gradients<T>(const MlpShape&, int, const T*, int, const T* const*, const T* const*,     \
                                        const T*, T*);
EDAC_INSTANTIATE_MLP(float)
EDAC_INSTANTIATE_MLP(double)

}  // namespace edac::nn
