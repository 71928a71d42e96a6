#include "core/embree_device.hpp"

#include <oneapi/tbb/task_arena.h>

#include <stdexcept>

namespace cadmate {

RTCDevice embree_device() {
    static RTCDevice device = rtcNewDevice(nullptr);
    if (!device) throw std::runtime_error("Embree: cannot create a device");
    return device;
}

void embree_single_threaded(const std::function<void()>& f) {
    // One slot, taken by the caller: Embree's parallel loops inside run serially here.
    tbb::task_arena one(1, 1);
    one.execute(f);
}

}  // namespace cadmate
