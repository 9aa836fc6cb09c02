#pragma once
// Everything of the CAN protocol: frame, version, constants, result and enum codes, the
// message table, the typed messages and the codec.
#include "granular/protocol/can_frame.hpp"
#include "granular/protocol/codec.hpp"
#include "granular/protocol/constants.hpp"
#include "granular/protocol/descriptors.hpp"
#include "granular/protocol/enums.hpp"
#include "granular/protocol/messages.hpp"
#include "granular/protocol/result.hpp"
#include "granular/protocol/version.hpp"
