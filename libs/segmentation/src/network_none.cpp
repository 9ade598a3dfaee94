// Built instead of network_torch.cpp when libtorch is absent (TK_WITH_TORCH off): the network
// functions throw, `segment predict --method geometric` and `segment eval` still work.
#include "tk/core/error.hpp"
#include "tk/segmentation/network.hpp"

namespace tk::segmentation {
namespace {
[[noreturn]] void NoTorch() {
  throw Error("this build of tunnelkit has no libtorch (configured with TK_WITH_TORCH=OFF or libtorch-dev missing): "
              "only 'segment predict --method geometric' and 'segment eval' work");
}
}  // namespace

bool TorchAvailable() { return false; }
struct Network::Impl {};
Network::Network(const NetworkOptions& options, std::uint64_t) : options_(options) { NoTorch(); }
Network::~Network() = default;
std::int64_t Network::ParameterCount() const { NoTorch(); }
std::string Network::UseDevice(const std::string&) { NoTorch(); }
void Network::Train(const std::vector<TrainBlock>&, const TrainOptions&, int, const std::function<void(const EpochLog&)>&) { NoTorch(); }
void Network::Predict(const std::vector<float>&, int, std::vector<float>*) { NoTorch(); }
void Network::SaveWeights(const std::filesystem::path&) const { NoTorch(); }
void Network::LoadWeights(const std::filesystem::path&) { NoTorch(); }
void Network::SaveOptimizer(const std::filesystem::path&) const { NoTorch(); }
void Network::LoadOptimizer(const std::filesystem::path&, const TrainOptions&) { NoTorch(); }
double GradientCheckMaxError(const std::string&, std::uint64_t) { NoTorch(); }

}  // namespace tk::segmentation
