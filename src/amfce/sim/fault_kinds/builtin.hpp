// The built-in fault types, each a unit of its own (sim/fault_kinds/*.cpp), registered by
// sim/fault_registry.cpp in this order (the order of the survival table's rows).
#pragma once

#include "amfce/sim/fault_spec.hpp"

namespace amfce::fault_kinds {

FaultKind rotorLoss();      // rotors.cpp: one rotor loses a share of its thrust and drag torque
FaultKind rotorStuck();     // rotors.cpp: one rotor's speed forced to 0
FaultKind sawJam();         // cut_faults.cpp: the cutting force multiplied for a short time
FaultKind branchBreak();    // cut_faults.cpp: the branch breaks off before the cut is through
FaultKind contactLoss();    // cut_faults.cpp: the blade out of the kerf for a while
FaultKind gust();           // gust.cpp: a 1-cos gust
FaultKind sensorNoise();    // estimate_faults.cpp: white noise on the estimate
FaultKind sensorBias();     // estimate_faults.cpp: constant offsets on the estimate
FaultKind estimateDelay();  // estimate_faults.cpp: the estimate lags the truth
FaultKind droppedStep();    // dropped_step.cpp: control steps skipped, the previous command held

}  // namespace amfce::fault_kinds
