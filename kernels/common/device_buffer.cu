// DeviceBuffer; see device_buffer.hpp.
#include <stdexcept>
#include <utility>

#include "kernels/common/cuda_check.cuh"
#include "kernels/common/device_buffer.hpp"

namespace cadmate::gpu {

DeviceBuffer::DeviceBuffer(size_t bytes) { reserve(bytes); }

DeviceBuffer::DeviceBuffer(DeviceBuffer&& o) noexcept
    : ptr_(std::exchange(o.ptr_, nullptr)), bytes_(std::exchange(o.bytes_, 0)) {}

DeviceBuffer& DeviceBuffer::operator=(DeviceBuffer&& o) noexcept {
    if (this != &o) {
        release();
        ptr_ = std::exchange(o.ptr_, nullptr);
        bytes_ = std::exchange(o.bytes_, 0);
    }
    return *this;
}

DeviceBuffer::~DeviceBuffer() { release(); }

void DeviceBuffer::release() noexcept {
    if (ptr_) cudaFree(ptr_);  // no throw from a destructor; a failed free leaks at worst
    ptr_ = nullptr;
    bytes_ = 0;
}

void DeviceBuffer::reserve(size_t bytes) {
    if (bytes <= bytes_) return;
    release();
    CADMATE_CUDA_CHECK(cudaMalloc(&ptr_, bytes));
    bytes_ = bytes;
}

void DeviceBuffer::upload(const void* host, size_t bytes, size_t offset) {
    if (offset + bytes > bytes_) throw std::out_of_range("DeviceBuffer::upload past the end");
    CADMATE_CUDA_CHECK(cudaMemcpy(static_cast<char*>(ptr_) + offset, host, bytes, cudaMemcpyHostToDevice));
}

void DeviceBuffer::download(void* host, size_t bytes, size_t offset) const {
    if (offset + bytes > bytes_) throw std::out_of_range("DeviceBuffer::download past the end");
    CADMATE_CUDA_CHECK(cudaMemcpy(host, static_cast<const char*>(ptr_) + offset, bytes, cudaMemcpyDeviceToHost));
}

void DeviceBuffer::fill_bytes(int value, size_t bytes, size_t offset) {
    if (offset + bytes > bytes_) throw std::out_of_range("DeviceBuffer::fill_bytes past the end");
    CADMATE_CUDA_CHECK(cudaMemset(static_cast<char*>(ptr_) + offset, value, bytes));
}

}  // namespace cadmate::gpu
