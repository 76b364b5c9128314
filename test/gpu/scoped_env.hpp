// An environment variable set for one scope: the CUDA solver reads its LAVA_CUDA_* overrides when it is made.
#pragma once

#include <cstdlib>
#include <string>
#include <utility>

namespace lava {

class ScopedEnv {
 public:
  ScopedEnv(std::string name, const std::string& value) : name_(std::move(name)) {
    setenv(name_.c_str(), value.c_str(), 1);
  }
  ~ScopedEnv() { unsetenv(name_.c_str()); }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  std::string name_;
};

}  // namespace lava
