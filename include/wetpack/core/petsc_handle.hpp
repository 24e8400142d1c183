// Ownership of PETSc objects: move-only handles that destroy what they hold (like the HDF5
// Handle of io/), and a log-stage guard that pops its stage on every path, exceptions
// included. A constructor that builds its PETSc objects into handles cannot leak on a throw.
#pragma once
#include <petscao.h>
#include <petscis.h>
#include <petscksp.h>
#include <petscmat.h>
#include <petscsf.h>
#include <petscsnes.h>
#include <petscvec.h>

#include <utility>

#include "wetpack/core/petsc_error.hpp"

namespace wetpack {

/// Owns one PETSc object of type T and destroys it with `Destroy` (VecDestroy, MatDestroy, …).
/// Move-only. Converts to T, so it is passed to PETSc calls as it is; `out()` gives the address
/// a Create call writes to (dropping what was held before).
template <class T, PetscErrorCode (*Destroy)(T*)> class PetscHandle {
public:
  PetscHandle() = default;
  /// Takes ownership of `object` (may be null).
  explicit PetscHandle(T object) : object_(object) {}
  ~PetscHandle() { reset(); }
  PetscHandle(const PetscHandle&) = delete;
  PetscHandle& operator=(const PetscHandle&) = delete;
  PetscHandle(PetscHandle&& other) noexcept : object_(std::exchange(other.object_, nullptr)) {}
  PetscHandle& operator=(PetscHandle&& other) noexcept {
    if (this != &other) {
      reset();
      object_ = std::exchange(other.object_, nullptr);
    }
    return *this;
  }

  T get() const { return object_; }
  operator T() const { return object_; } // NOLINT: a handle is used where PETSc wants T
  explicit operator bool() const { return object_ != nullptr; }
  /// Destroys the held object (if any) and returns where a Create call writes the new one.
  T* out() {
    reset();
    return &object_;
  }
  /// Destroys the held object; a failing destroy is ignored (it runs in destructors).
  void reset() {
    if (object_)
      Destroy(&object_);
    object_ = nullptr;
  }
  /// Gives up ownership.
  T release() { return std::exchange(object_, nullptr); }

private:
  T object_ = nullptr;
};

using VecHandle = PetscHandle<Vec, VecDestroy>;
using MatHandle = PetscHandle<Mat, MatDestroy>;
using SnesHandle = PetscHandle<SNES, SNESDestroy>;
using KspHandle = PetscHandle<KSP, KSPDestroy>;
using IsHandle = PetscHandle<IS, ISDestroy>;
using ScatterHandle = PetscHandle<VecScatter, VecScatterDestroy>;
using AoHandle = PetscHandle<AO, AODestroy>;
using SfHandle = PetscHandle<PetscSF, PetscSFDestroy>;

/// A duplicate of `v` (same layout and ghosts), owned.
inline VecHandle duplicate(Vec v) {
  VecHandle h;
  WP_PETSC(VecDuplicate(v, h.out()));
  return h;
}

/// Pushes a log stage for its lifetime; the stage is popped on every path out of the scope.
class StageGuard {
public:
  explicit StageGuard(PetscLogStage stage) { WP_PETSC(PetscLogStagePush(stage)); }
  ~StageGuard() { PetscLogStagePop(); }
  StageGuard(const StageGuard&) = delete;
  StageGuard& operator=(const StageGuard&) = delete;
};

} // namespace wetpack
