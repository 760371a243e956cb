#pragma once
// tof::Function<R(Args...)>: a copyable callable that owns what it was made from (a lambda
// and its captures), as std::function does. It is here so that the plugin interface
// (tof/sensor/stage.h) need not include <functional>, which alone preprocesses to more lines
// than the rest of that interface together; a plugin compiles against a few standard headers
// only.
#include <cstddef>
#include <type_traits>
#include <utility>

namespace tof {

template <class Signature>
class Function;

template <class R, class... Args>
class Function<R(Args...)> {
 public:
  Function() = default;
  Function(std::nullptr_t) {}
  template <class F, class = std::enable_if_t<!std::is_same_v<std::decay_t<F>, Function> &&
                                              std::is_invocable_r_v<R, std::decay_t<F>&, Args...>>>
  Function(F&& f) : callable_(new Holder<std::decay_t<F>>(std::forward<F>(f))) {}
  Function(const Function& other) : callable_(other.callable_ ? other.callable_->copy() : nullptr) {}
  Function(Function&& other) noexcept : callable_(std::exchange(other.callable_, nullptr)) {}
  Function& operator=(Function other) noexcept {
    std::swap(callable_, other.callable_);
    return *this;
  }
  ~Function() { delete callable_; }

  explicit operator bool() const { return callable_ != nullptr; }
  // Calling an empty Function is a programming error, as for std::function (which throws
  // bad_function_call); here it dereferences null.
  R operator()(Args... args) const { return callable_->call(std::forward<Args>(args)...); }

 private:
  struct Callable {
    virtual ~Callable() = default;
    virtual R call(Args... args) = 0;
    virtual Callable* copy() const = 0;
  };
  template <class F>
  struct Holder final : Callable {
    template <class G>
    explicit Holder(G&& g) : f(std::forward<G>(g)) {}
    R call(Args... args) override { return static_cast<R>(f(std::forward<Args>(args)...)); }
    Callable* copy() const override { return new Holder(f); }
    F f;
  };
  Callable* callable_ = nullptr;
};

}  // namespace tof
