// Building blocks of the IMoS networks (imos-method.md §1.5, §1.8), in libtorch.
#ifndef IMOS_MODEL_LAYERS_H_
#define IMOS_MODEL_LAYERS_H_

#include <torch/torch.h>

namespace imos::model {

/// ResBlock(Fin, Fout): main = Linear(Fin,H) BN LeakyReLU(0.2) Dropout(0.1) Linear(H,Fout) BN;
/// skip = identity (Fin == Fout) or LeakyReLU(Linear(Fin,Fout)); out = skip + main, then
/// LeakyReLU when `final_nl`. The reference keeps final_nl on the output layer too (defect 15);
/// imos turns it off there so outputs are linear.
struct ResBlockImpl : torch::nn::Module {
  ResBlockImpl(int64_t fin, int64_t fout, int64_t hidden = 256, bool final_nl = true);
  torch::Tensor forward(const torch::Tensor& x);

  torch::nn::Linear fc1{nullptr}, fc2{nullptr}, skip{nullptr};
  torch::nn::LayerNorm norm1{nullptr}, norm2{nullptr};
  torch::nn::Dropout drop{nullptr};
  bool final_nl;
};
TORCH_MODULE(ResBlock);

/// Spatial self-attention over the 16 body joints of one frame (imos-method.md §1.8): tokens
/// (B,16,6) plus 1e-3 x the sinusoidal joint-index encoding; `layers` x [bias-free q,k,v
/// Linear(6 -> heads*dk), softmax(q k^T / sqrt(dk)) v, Linear(heads*dk -> 6), dropout,
/// residual, LayerNorm over the whole (16,6) slab]. No feed-forward, no mask.
struct JointAttentionImpl : torch::nn::Module {
  JointAttentionImpl(int64_t tokens = 16, int64_t dim = 6, int64_t layers = 4, int64_t heads = 4, int64_t dk = 16);
  /// x (B,16,6) -> (B,16,6)
  torch::Tensor forward(const torch::Tensor& x);

  int64_t tokens, dim, heads, dk;
  torch::Tensor pe;  // (16,6) buffer
  std::vector<torch::nn::Linear> q, k, v, o;
  std::vector<torch::nn::LayerNorm> norm;
  torch::nn::Dropout drop{nullptr};
};
TORCH_MODULE(JointAttention);

/// Initialisation N(0, 0.02) for Linear weights and biases (§1.5). The normalisation layers keep
/// gamma 1, beta 0 rather than the reference's N(0, 0.02) (defect 16).
void init_weights(torch::nn::Module& m);

// Differentiable rotation helpers. 6D = first two rows of R.
/// (..., 6) -> (..., 3, 3) by Gram-Schmidt on the rows.
torch::Tensor matrix_from_rot6d(const torch::Tensor& d6);
/// (..., 3, 3) -> (..., 6)
torch::Tensor rot6d_from_matrix(const torch::Tensor& R);
/// (..., 3) axis-angle -> (..., 3, 3), Rodrigues (safe at 0).
torch::Tensor matrix_from_axis_angle(const torch::Tensor& r);

}  // namespace imos::model

#endif  // IMOS_MODEL_LAYERS_H_
