// Container, the public class (ocp/container.hpp): forwards to Container::Impl, whose parts live
// in the files container_impl.hpp lists. Here too: starting the components, for every executor.
#include "container_impl.hpp"

#include <spdlog/spdlog.h>

#include <exception>

namespace ocp {

void Container::Impl::start_components() {
  for (auto& inst : assembly.instances()) {
    inst.slot->request_stop = [this](const std::string& why) {
      std::lock_guard<std::mutex> l(stop_request_lock);
      if (stop_request.empty()) stop_request = why;
      stop_requested.store(true, std::memory_order_release);
    };
    try {
      inst.component->start();
    } catch (const std::exception& e) {
      inst.slot->failed = true;
      inst.slot->anomaly = std::string("start() threw: ") + e.what();
      inst.slot->logger->error("{}", inst.slot->anomaly);
    }
  }
}

Container::Container(Assembly& assembly, RunOptions options)
    : impl_(std::make_unique<Impl>(assembly, std::move(options))) {}
Container::~Container() = default;
void Container::connect() { impl_->connect(); }
RunSummary Container::run_lockstep() { return impl_->run_lockstep(); }
RunSummary Container::run_follower() { return impl_->run_follower(); }
RunSummary Container::run_realtime() { return impl_->run_realtime(); }
std::string Container::health_table() const { return impl_->health_table(); }
std::map<std::string, std::map<std::string, std::int64_t>> Container::counters() const {
  return impl_->counters();
}
std::vector<TaskReport> Container::task_reports() const { return impl_->task_reports(); }

}  // namespace ocp
