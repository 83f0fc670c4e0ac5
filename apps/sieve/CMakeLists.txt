# The `sieve` CLI: parsing only, no algorithms (they live in src/).
add_executable(sieve
  main.cpp
  cli.cpp
  cmd_info.cpp
  cmd_convert.cpp
  cmd_simulate.cpp
  cmd_evaluate.cpp
  cmd_ground.cpp
  cmd_segment.cpp
  cmd_map.cpp
  cmd_classify.cpp
  cmd_export.cpp
  cmd_plan.cpp
  cmd_report.cpp
)
target_link_libraries(sieve PRIVATE sieve_lib CLI11::CLI11)
target_compile_definitions(sieve PRIVATE SIEVE_VERSION="${PROJECT_VERSION}")
# CLI11 costs ~15 s per translation unit (measured): compile it once.
target_precompile_headers(sieve PRIVATE <CLI/CLI.hpp>)
sieve_warnings(sieve)
