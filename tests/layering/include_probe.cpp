// Built twice by build_check.cmake: linked with dancerl_nn it compiles; linked with
// dancerl_common alone, "core/nn/gemm.hpp" is not on its include path and the build fails.
#include "core/common/error.hpp"
#include "core/nn/gemm.hpp"

int main() {
  return dancerl::nn::Index{0} == 0 ? 0 : 1;
}
