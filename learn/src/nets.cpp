#include "nets.h"

namespace tandem::learn::detail {

MlpImpl::MlpImpl(int inputs, const std::vector<int>& hidden, int outputs) {
  int in = inputs;
  for (std::size_t k = 0; k <= hidden.size(); ++k) {
    const int out = k < hidden.size() ? hidden[k] : outputs;
    layers.push_back(register_module("l" + std::to_string(k), torch::nn::Linear(in, out)));
    in = out;
  }
}

torch::Tensor MlpImpl::forward(torch::Tensor x) {
  for (std::size_t k = 0; k + 1 < layers.size(); ++k) x = torch::elu(layers[k]->forward(x));
  return layers.back()->forward(x);
}

ActorImpl::ActorImpl(int observations, const std::vector<int>& hidden, int actions)
    : mlp(register_module("mlp", Mlp(observations, hidden, actions))),
      log_std(register_parameter("log_std", torch::zeros({actions}))) {}

RunningMeanStd::RunningMeanStd(int size)
    : mean(torch::zeros({size}, torch::kFloat64)), var(torch::ones({size}, torch::kFloat64)) {}

void RunningMeanStd::update(const torch::Tensor& rows) {
  const torch::Tensor x = rows.to(torch::kFloat64);
  const double n = static_cast<double>(x.size(0));
  const torch::Tensor batch_mean = x.mean(0), batch_var = x.var(0, /*unbiased=*/false);
  const torch::Tensor delta = batch_mean - mean;
  const double total = count + n;
  mean = mean + delta * (n / total);
  var = (var * count + batch_var * n + delta * delta * (count * n / total)) / total;
  count = total;
}

torch::Tensor RunningMeanStd::normalize(const torch::Tensor& x, double clip) const {
  return ((x - mean.to(x.dtype())) / torch::sqrt(var.to(x.dtype()) + 1e-5)).clamp(-clip, clip);
}

torch::Tensor RunningMeanStd::denormalize(const torch::Tensor& x) const {
  return x * torch::sqrt(var.to(x.dtype()) + 1e-5) + mean.to(x.dtype());
}

void copy_parameters(torch::nn::Module& to, const torch::nn::Module& from) {
  torch::NoGradGuard guard;
  auto dst = to.parameters(), src = from.parameters();
  for (std::size_t i = 0; i < dst.size(); ++i) dst[i].copy_(src[i]);
}

}  // namespace tandem::learn::detail
