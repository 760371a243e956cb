#include "coin_setup.h"

#include <Inventor/SoDB.h>
#include <Inventor/VRMLnodes/SoVRMLInline.h>
#include <pthread.h>

#include <mutex>
#include <regex>

#include "isolated_import.h"

namespace tof {
namespace {

std::recursive_mutex& coin_mutex() {
  static std::recursive_mutex m;
  return m;
}

[[maybe_unused]] const int g_coin_fork_guard = [] {
  ::pthread_atfork([] { coin_mutex().lock(); }, [] { coin_mutex().unlock(); }, nullptr);
  return 0;
}();

}  // namespace

CoinLock::CoinLock() : held_(!in_import_child()) {
  if (held_) coin_mutex().lock();
}

CoinLock::~CoinLock() {
  if (held_) coin_mutex().unlock();
}

void init_coin() {
  static std::once_flag once;
  std::call_once(once, [] {
    SoDB::init();
    SoVRMLInline::setReadAsSoFile(TRUE);  // Inline children are read while parsing
  });
}

Eigen::Affine3d to_eigen(const SbMatrix& m) {
  // Coin multiplies row vectors (v' = v M): the translation sits in the last row.
  Eigen::Affine3d a = Eigen::Affine3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) a.matrix()(r, c) = m[c][r];
  return a;
}

void on_error(const SoError* error, void* data) {
  static_cast<Collected*>(data)->errors.emplace_back(error->getDebugString().getString());
}

InputError read_error(const std::string& path, const std::vector<std::string>& errors, const std::string& fallback) {
  std::string message = errors.empty() ? fallback : errors.front();
  SourceLoc loc{path};
  std::smatch m;
  if (std::regex_search(message, m, std::regex("line (\\d{1,9})\\b"))) {
    loc.line = std::stoi(m[1]);
    loc.column = 1;
  }
  // Coin's messages span lines; keep them on one.
  std::string flat;
  for (char ch : message) flat += (ch == '\n' || ch == '\r') ? ' ' : ch;
  while (!flat.empty() && flat.back() == ' ') flat.pop_back();
  return InputError(loc, "cannot read VRML: " + flat);
}

}  // namespace tof
