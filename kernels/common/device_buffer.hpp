// A block of device memory owned by one object (RAII, move-only), usable from host code
// without CUDA headers: cudaMalloc on construction, cudaFree on destruction. Copies are
// synchronous (cudaMemcpy); a CUDA failure throws std::runtime_error (cuda_check.cuh).
#pragma once

#include <cstddef>
#include <vector>

namespace cadmate::gpu {

class DeviceBuffer {
public:
    DeviceBuffer() = default;
    explicit DeviceBuffer(size_t bytes);
    DeviceBuffer(const DeviceBuffer&) = delete;
    DeviceBuffer& operator=(const DeviceBuffer&) = delete;
    DeviceBuffer(DeviceBuffer&& o) noexcept;
    DeviceBuffer& operator=(DeviceBuffer&& o) noexcept;
    ~DeviceBuffer();

    void* data() const { return ptr_; }
    template <class T>
    T* as() const { return static_cast<T*>(ptr_); }
    size_t bytes() const { return bytes_; }

    // Grows (never shrinks) to at least `bytes`; the contents are lost when it grows.
    void reserve(size_t bytes);
    void upload(const void* host, size_t bytes, size_t offset = 0);
    void download(void* host, size_t bytes, size_t offset = 0) const;
    void fill_bytes(int value, size_t bytes, size_t offset = 0);

    template <class T>
    static DeviceBuffer from(const std::vector<T>& v) {
        DeviceBuffer b(v.size() * sizeof(T));
        if (!v.empty()) b.upload(v.data(), v.size() * sizeof(T));
        return b;
    }

private:
    void release() noexcept;
    void* ptr_ = nullptr;
    size_t bytes_ = 0;
};

}  // namespace cadmate::gpu
