#pragma once
// Coin3D's process-wide setup, shared by the VRML97 loader and its animation: the lock around
// Coin's global state, its one-time initialisation, and its errors as tofsim's.
#include <Inventor/SbLinear.h>
#include <Inventor/errors/SoError.h>

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "tof/core/error.h"

namespace tof {

// Holds the Coin lock (Coin keeps global state: type system, search directories, error
// handlers, the scene graphs of animated models; one user at a time). In the importer's child
// process (single-threaded, and the lock may have been held by a parent thread at fork time)
// it takes nothing; a fork waits until no thread is inside Coin, so the child's copy of Coin's
// state is whole. Recursive: a graph released while loading (on an error) takes it again.
class CoinLock {
 public:
  CoinLock();
  ~CoinLock();
  CoinLock(const CoinLock&) = delete;
  CoinLock& operator=(const CoinLock&) = delete;

 private:
  bool held_;
};

// SoDB::init and Inline reading, once per process; call with the lock held.
void init_coin();

// Coin's matrix (row vectors, v' = v M) as an Eigen transform (column vectors).
Eigen::Affine3d to_eigen(const SbMatrix& m);

// Coin's read and debug errors, collected while a file is read.
struct Collected {
  std::vector<std::string> errors;
};
void on_error(const SoError* error, void* data);

// Coin reports "... Occurred at line 12 in foo.wrl": turns that into foo.wrl:12:1.
InputError read_error(const std::string& path, const std::vector<std::string>& errors, const std::string& fallback);

}  // namespace tof
