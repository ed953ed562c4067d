#include "nn/mlp.h"

#include <algorithm>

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

template <class T>
void dense_forward(int B, int in, int out, const T* x, int ldx, const T* W, const T* b, T* y, bool relu) {
  if (out == 1) {
    // A GEMV: a library GEMM call costs more than the arithmetic here.
    for (int r = 0; r < B; ++r) {
      const T* xr = x + static_cast<std::size_t>(r) * ldx;
      T acc = 0;
      for (int k = 0; k < in; ++k) acc += xr[k] * W[k];
      acc += b[0];
      y[r] = relu && acc < 0 ? T(0) : acc;
    }
    return;
  }
  // GEMM into y, then bias and ReLU in one pass over it.
  gemm(false, false, B, out, in, T(1), x, ldx, W, out, T(0), y, out);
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
void mlp_forward(const MlpShape& shape, const T* params, int B, const T* x, int ldx, T* const* hidden, T* out) {
  const int L = shape.num_hidden();
  const T* input = x;
  int ld = ldx;
  for (int l = 0; l <= L; ++l) {
    const bool last = l == L;
    T* y = last ? out : hidden[l];
    dense_forward(B, shape.sizes[l], shape.sizes[l + 1], input, ld, params + shape.weight_offset[l],
                  params + shape.bias_offset[l], y, !last);
    input = y;
    ld = shape.sizes[l + 1];
  }
}

namespace {

template <class T>
void apply_mask(std::size_t n, const T* h, T* d) {
  for (std::size_t i = 0; i < n; ++i) d[i] = h[i] > T(0) ? d[i] : T(0);
}

}  // namespace

template <class T>
void mlp_backward_deltas(const MlpShape& shape, const T* params, int B, const T* const* hidden, const T* seed,
                         T* const* delta) {
  const int L = shape.num_hidden();
  const int out = shape.out();
  const int top = shape.width(L - 1);
  const T* W_out = params + shape.weight_offset[L];
  T* d = delta[L - 1];
  const T* h = hidden[L - 1];
  if (out == 1) {
    for (int r = 0; r < B; ++r) {
      const T s = seed ? seed[r] : T(1);
      const T* hr = h + static_cast<std::size_t>(r) * top;
      T* dr = d + static_cast<std::size_t>(r) * top;
      for (int k = 0; k < top; ++k) dr[k] = hr[k] > T(0) ? s * W_out[k] : T(0);
    }
  } else {
    gemm(false, true, B, top, out, T(1), seed, out, W_out, out, T(0), d, top);
    apply_mask(static_cast<std::size_t>(B) * top, h, d);
  }
  for (int l = L - 2; l >= 0; --l) {
    const int w = shape.width(l), w_up = shape.width(l + 1);
    gemm(false, true, B, w, w_up, T(1), delta[l + 1], w_up, params + shape.weight_offset[l + 1], w_up, T(0),
         delta[l], w);
    apply_mask(static_cast<std::size_t>(B) * w, hidden[l], delta[l]);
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
void mlp_tangent_forward(const MlpShape& shape, const T* params, int B, const T* dx, int lddx, int col, int count,
                         const T* const* hidden, T* const* tangent) {
  const int L = shape.num_hidden();
  const int w0 = shape.width(0);
  const T* W_cols = params + shape.weight_offset[0] + static_cast<std::size_t>(col) * w0;
  gemm(false, false, B, w0, count, T(1), dx, lddx, W_cols, w0, T(0), tangent[0], w0);
  apply_mask(static_cast<std::size_t>(B) * w0, hidden[0], tangent[0]);
  for (int l = 1; l < L; ++l) {
    const int w_in = shape.width(l - 1), w = shape.width(l);
    gemm(false, false, B, w, w_in, T(1), tangent[l - 1], w_in, params + shape.weight_offset[l], w, T(0), tangent[l],
         w);
    apply_mask(static_cast<std::size_t>(B) * w, hidden[l], tangent[l]);
  }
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
  const int L = shape.num_hidden();
  for (int l = 0; l <= L; ++l) {
    const T* left = l == 0 ? x : hidden[l - 1];
    const int ldl = l == 0 ? ldx : shape.width(l - 1);
    const T* d = l == L ? seed : delta[l];
    dense_weight_gradient(B, shape.sizes[l], shape.sizes[l + 1], left, ldl, d, static_cast<const T*>(nullptr),
                          grads + shape.weight_offset[l], grads + shape.bias_offset[l]);
  }
}

#define EDAC_INSTANTIATE_MLP(T)                                                                                   \
  template class LayerBuffers<T>;                                                                                 \
  template void dense_forward<T>(int, int, int, const T*, int, const T*, const T*, T*, bool);                      \
  template void mlp_forward<T>(const MlpShape&, const T*, int, const T*, int, T* const*, T*);                      \
  template void mlp_backward_deltas<T>(const MlpShape&, const T*, int, const T* const*, const T*, T* const*);       \
  template void mlp_input_gradient<T>(const MlpShape&, const T*, int, const T*, int, int, T*, int);                \
  template void mlp_tangent_forward<T>(const MlpShape&, const T*, int, const T*, int, int, int, const T* const*,   \
                                       T* const*);                                                                \
  template void dense_weight_gradient<T>(int, int, int, const T*, int, const T*, const T*, T*, T*);                \
  template void mlp_weight_gradients<T>(const MlpShape&, int, const T*, int, const T* const*, const T* const*,     \
                                        const T*, T*);
EDAC_INSTANTIATE_MLP(float)
EDAC_INSTANTIATE_MLP(double)

}  // namespace edac::nn
