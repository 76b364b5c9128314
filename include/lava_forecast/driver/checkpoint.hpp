// Checkpoints: a nowcast written to a file and read back, so that a restart keeps the lava on the ground.
//
// The file is binary, little-endian: the magic line "lava_forecast nowcast checkpoint\n", a format version, the
// payload's length, the payload (NowcastSnapshot: epoch, vents, terrain with its edits, the driver's state) and
// an FNV-1a 64 checksum of the payload. It is written to a temporary file and renamed over the target, so a
// crash mid-write leaves the previous checkpoint whole.
#pragma once

#include <string>
#include <string_view>

#include "lava_forecast/driver/nowcaster.hpp"

namespace lava {

/// Writes `s` to `path` atomically. Throws InputError naming the path when it cannot be written.
void writeCheckpoint(const std::string& path, const NowcastSnapshot& s);
/// Reads a checkpoint. Throws InputError naming the problem: a missing or unreadable file, not a checkpoint
/// (another file), another format version, a checksum that does not match (corrupt), a truncated payload.
NowcastSnapshot readCheckpoint(const std::string& path);
/// The decoder behind readCheckpoint's envelope: a payload (what the checksum covers) to a snapshot; `name` (the
/// file) goes into the errors. Throws InputError on a truncated payload, a grid whose cells do not match its size,
/// or bytes past the state. Also the checkpoint fuzz target's entry, which a checksum would otherwise stop.
NowcastSnapshot decodeCheckpointPayload(std::string_view payload, const std::string& name);

}  // namespace lava
