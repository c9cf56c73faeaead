# tandem::learn — the insertion policies of the paper's §4 on libtorch: PPO (the reference's settings) on the batched
# insertion environment, TorchScript export of the actor (policy.pt, policy.json), the stochastic evaluation policy
# and the deployment controller (PLAI). libtorch's headers are seen by learn/src only: they take long to compile.
add_library(tandem_learn
  src/nets.cpp
  src/policy.cpp
  src/policy_file.cpp
  src/ppo.cpp
)
add_library(tandem::learn ALIAS tandem_learn)
target_include_directories(tandem_learn PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_compile_definitions(tandem_learn PRIVATE "TANDEM_POLICY_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}/policies\"")
target_link_libraries(tandem_learn PUBLIC tandem::sim PRIVATE ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
# Debian's TorchConfig adds -D_GLIBCXX_USE_CXX11_ABI and its include folders through the imported targets.
# libtorch's headers cost about a minute per translation unit: parse them once.
target_precompile_headers(tandem_learn PRIVATE <torch/torch.h> <torch/script.h>)
