// Converters of the EMG topics (EmgFrame, EmgDeviceStatus, Activation, Calibration) and
// of the simulated surgeon's MuscleDrive, between the IDL structs and avf::emg's types.
#pragma once

#include "avf/dds/types.hpp"
#include "avf/emg/calibration.hpp"
#include "avf/emg/emg_bridge.hpp"
#include "avf/emg/emg_processor.hpp"

namespace avf::dds {

msg::EmgSourceKind source_to_msg(emg::SourceKind kind);

// seq, flags, lost samples and the samples; stamp, source and rate are the caller's.
void frame_to_msg(const emg::EmgFrame& frame, msg::EmgFrame& out);
emg::EmgSample sample_from_msg(const msg::EmgSample& s);

// Everything but the source kind (the caller's), stamped now; strings cut to their fields.
void status_to_msg(const emg::EmgBridgeStatus& status, msg::EmgDeviceStatus& out);

emg::ChannelVector drive_from_msg(const msg::MuscleDrive& m);

// gamma, MAV, clutch and health; stamp and seq are the caller's.
void activation_to_msg(const emg::ActivationOutput& a, msg::Activation& out);

// A valid calibration; the subject cut to its field.
void calibration_to_msg(const emg::Calibration& c, msg::Calibration& out);

}  // namespace avf::dds
