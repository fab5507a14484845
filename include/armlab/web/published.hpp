#pragma once
// The newest text a web thread serves (a state, a metrics page, a camera frame), swapped whole by
// the thread that makes it: a reader copies the pointer and reads the text outside the lock,
// which is held only for that copy. A new text is a new pointer, so a reader can tell that it
// changed (the live feed sends it then). libstdc++ 12's atomic<shared_ptr> would say the same,
// but hides its lock from TSan; a plain mutex can be checked.

#include <memory>
#include <mutex>
#include <string>

namespace armlab::web {

class Published {
 public:
  void set(std::string text) {
    auto next = std::make_shared<const std::string>(std::move(text));
    std::lock_guard lock(mutex_);
    text_.swap(next);
  }
  // Null until the first set().
  std::shared_ptr<const std::string> get() const {
    std::lock_guard lock(mutex_);
    return text_;
  }

 private:
  mutable std::mutex mutex_;
  std::shared_ptr<const std::string> text_;
};

}  // namespace armlab::web
