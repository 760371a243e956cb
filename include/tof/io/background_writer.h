#pragma once
// Export off the render thread: frames wait in a bounded queue for writer threads, so that
// rendering the next frame overlaps writing the last ones while memory stays bounded by the
// queue's capacity.
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "tof/core/frame.h"

namespace tof {

class BackgroundWriter {
 public:
  // `write` is called on one of `threads` writer threads, concurrently for different frames.
  BackgroundWriter(std::function<void(const Frame&)> write, int threads, int capacity);
  ~BackgroundWriter();  // waits for the queue (errors are dropped: call finish() to see them)
  BackgroundWriter(const BackgroundWriter&) = delete;
  BackgroundWriter& operator=(const BackgroundWriter&) = delete;

  // Queues a frame, blocking while the queue is full. After a writer failed it throws that
  // error instead: nothing more is written, what was complete stays.
  void push(Frame frame);
  // Waits until every queued frame is written; rethrows the first writer error.
  void finish();
  int written() const;

 private:
  void work();

  std::function<void(const Frame&)> write_;
  size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Frame> queue_;
  int busy_ = 0, written_ = 0;
  bool closing_ = false;
  std::exception_ptr error_;
  std::vector<std::thread> threads_;
};

}  // namespace tof
