#pragma once
// Errors of the perception pipeline.
#include "granular/common/errors.hpp"

namespace granular::perception {

/// The image cannot be analysed: empty or unreadable image, wrong type, no container found,
/// a camera that cannot deliver a frame. In a running cell this is a fault of the cell (a
/// camera knocked out of place, a lamp off), so it derives from CellFault (CLI exit 1).
class PerceptionError : public CellFault {
 public:
  using CellFault::CellFault;
};

}  // namespace granular::perception
