// Scene YAML text (the CLI's input) from arbitrary bytes. The terrain path is resolved but never opened here.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_contract.hpp"
#include "lava_forecast/io/scene_yaml.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  return lava_fuzz::expectInputErrorOnly([&] { lava::parseScene(text, "/nonexistent_fuzz_dir", "fuzz input"); });
}
