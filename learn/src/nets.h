#pragma once
// The networks of the insertion policies (libtorch; only learn/src sees this header): an ELU MLP, the actor (MLP
// mean and a state-independent log σ) and the critic, and the running mean and variance that normalise inputs and
// values (rl_games' RunningMeanStd).
#include <torch/torch.h>

#include <vector>

namespace tandem::learn::detail {

/// An MLP of ELU hidden layers and a linear output.
struct MlpImpl : torch::nn::Module {
  MlpImpl(int inputs, const std::vector<int>& hidden, int outputs);
  torch::Tensor forward(torch::Tensor x);
  std::vector<torch::nn::Linear> layers;
};
TORCH_MODULE(Mlp);

/// The actor: mean = MLP(normalised observation), log σ one learned value per action dimension (initialised to 0).
struct ActorImpl : torch::nn::Module {
  ActorImpl(int observations, const std::vector<int>& hidden, int actions);
  torch::Tensor forward(torch::Tensor x) { return mlp->forward(x); }
  Mlp mlp;
  torch::Tensor log_std;
};
TORCH_MODULE(Actor);

/// Running mean and variance of a stream of rows (Chan et al.'s parallel update), float64 like rl_games'.
struct RunningMeanStd {
  explicit RunningMeanStd(int size = 1);
  void update(const torch::Tensor& rows);  ///< rows: [n, size]
  torch::Tensor normalize(const torch::Tensor& x, double clip) const;  ///< (x − mean)/√(var + 1e−5), clamped ±clip
  torch::Tensor denormalize(const torch::Tensor& x) const;
  torch::Tensor mean, var;  ///< [size], float64
  double count = 1e-4;
};

/// Copies every parameter of `from` into `to` (same architecture).
void copy_parameters(torch::nn::Module& to, const torch::nn::Module& from);

}  // namespace tandem::learn::detail
