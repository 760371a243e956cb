#include "tof/io/background_writer.h"

namespace tof {

BackgroundWriter::BackgroundWriter(std::function<void(const Frame&)> write, int threads, int capacity)
    : write_(std::move(write)), capacity_(size_t(std::max(1, capacity))) {
  for (int i = 0; i < std::max(1, threads); ++i) threads_.emplace_back([this] { work(); });
}

BackgroundWriter::~BackgroundWriter() {
  {
    std::lock_guard lock(mutex_);
    closing_ = true;
  }
  changed_.notify_all();
  for (auto& t : threads_) t.join();
}

void BackgroundWriter::push(Frame frame) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return queue_.size() < capacity_ || error_; });
  if (error_) std::rethrow_exception(error_);
  queue_.push_back(std::move(frame));
  changed_.notify_all();
}

void BackgroundWriter::finish() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return (queue_.empty() && busy_ == 0) || error_; });
  if (error_) {
    // Let the writers still busy finish their file (it is complete or absent either way).
    changed_.wait(lock, [&] { return busy_ == 0; });
    std::rethrow_exception(error_);
  }
}

int BackgroundWriter::written() const {
  std::lock_guard lock(mutex_);
  return written_;
}

void BackgroundWriter::work() {
  std::unique_lock lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return !queue_.empty() || closing_; });
    if (queue_.empty()) return;  // closing, nothing left
    Frame frame = std::move(queue_.front());
    queue_.pop_front();
    if (error_) continue;  // after a failure nothing more is written
    ++busy_;
    changed_.notify_all();  // room in the queue
    lock.unlock();
    std::exception_ptr failure;
    try {
      write_(frame);
    } catch (...) {
      failure = std::current_exception();
    }
    lock.lock();
    --busy_;
    if (failure && !error_) error_ = failure;
    if (!failure) ++written_;
    changed_.notify_all();
  }
}

}  // namespace tof
