# nrlab_classical: classical global illumination (SH irradiance probes, DDGI, radiosity, ...).
# Like core, it never includes LibTorch.
nrlab_add_library(nrlab_classical ${CMAKE_CURRENT_SOURCE_DIR} PUBLIC_LIBS nrlab_core)
