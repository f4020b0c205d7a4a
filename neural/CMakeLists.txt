# nrlab_neural: everything that uses LibTorch (encodings, MLPs, losses, optimizers, trainer,
# models). torch/torch.h is compiled once into a precompiled header: a translation unit that
# includes it takes about 20 s otherwise.
nrlab_add_library(nrlab_neural ${CMAKE_CURRENT_SOURCE_DIR} PUBLIC_LIBS nrlab_core nrlab_datasets ${TORCH_LIBRARIES})
target_precompile_headers(nrlab_neural PRIVATE <torch/torch.h>)
# LibTorch's headers are not warning-free under -Wextra -Wpedantic; they are system headers here.
target_include_directories(nrlab_neural SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
# The fused hash-grid loops include no LibTorch: they skip the precompiled header, and
# -fno-trapping-math lets GCC vectorize floor() (it changes no result, only FP exception flags).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/encoding/hashgrid_kernels.cpp PROPERTIES
  SKIP_PRECOMPILE_HEADERS ON COMPILE_OPTIONS "-fno-trapping-math")
# The fused MLP's kernels include no LibTorch either; -ffp-contract=fast (GCC's default for
# C++, made explicit here) makes each multiply-add of its vector code one FMA instruction.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/network/fused_mlp_kernels.cpp PROPERTIES
  SKIP_PRECOMPILE_HEADERS ON COMPILE_OPTIONS "-ffp-contract=fast")
# Adam's loops: no LibTorch; -fno-math-errno lets the square root vectorize (no errno for
# negative inputs, which v never is); without contraction the row-lazy and the dense loop give
# the same bits (GCC fuses multiply-adds differently in differently shaped loops).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/optim/adam_kernels.cpp PROPERTIES
  SKIP_PRECOMPILE_HEADERS ON COMPILE_OPTIONS "-fno-math-errno;-ffp-contract=off")
# The AVX-512 forward (runtime dispatch; its kernels carry target attributes) spells out every
# fused multiply-add itself: -ffp-contract=off keeps GCC from fusing any other mul and add, so
# that it rounds exactly as the portable loops do.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/encoding/hashgrid_forward_avx512.cpp
  PROPERTIES SKIP_PRECOMPILE_HEADERS ON COMPILE_OPTIONS "-fno-trapping-math;-ffp-contract=off")
# The splatting kernels include no LibTorch. Without contraction the backward pass recomputes
# each pixel's alpha with exactly the forward pass's rounding, so both make the same
# skip/stop decisions.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/gaussians/rasterize_kernels.cpp
  PROPERTIES SKIP_PRECOMPILE_HEADERS ON COMPILE_OPTIONS "-ffp-contract=off")
