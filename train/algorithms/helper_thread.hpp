// One persistent thread that runs a task while its owner runs another (the PPO update runs the
// critic's half of each minibatch on it, ppo.cpp).
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

namespace phasesync_train {

// One persistent thread that runs a task while its owner runs another. Persistent because torch
// sets up each new thread that calls it once, re-creating its pthreadpool: with a thread started
// per minibatch, the pool's spinning workers took 11 % of the process.
class HelperThread {
 public:
  HelperThread() : thread_([this] { loop(); }) {}
  ~HelperThread() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  HelperThread(const HelperThread&) = delete;
  HelperThread& operator=(const HelperThread&) = delete;

  void start(std::function<void()> task) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      task_ = std::move(task);
      error_ = nullptr;
      done_ = false;
    }
    wake_.notify_all();
  }
  // Waits for the task; rethrows what it threw.
  void wait() {
    std::unique_lock<std::mutex> lock(mutex_);
    wake_.wait(lock, [this] { return done_; });
    if (error_) std::rethrow_exception(error_);
  }

 private:
  void loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [this] { return stop_ || task_ != nullptr; });
      if (stop_) return;
      std::function<void()> task = std::move(task_);
      task_ = nullptr;
      lock.unlock();
      std::exception_ptr error;
      try {
        task();
      } catch (...) {
        error = std::current_exception();
      }
      lock.lock();
      error_ = error;
      done_ = true;
      wake_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  std::function<void()> task_;
  std::exception_ptr error_;
  bool done_ = true, stop_ = false;
  std::thread thread_;  // last: it starts in the constructor and uses the members above
};

}  // namespace phasesync_train
