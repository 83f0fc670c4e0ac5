# libFuzzer targets, one per reader (issue 23; `make fuzz` builds and runs them, docs/hardening.md).
set(SIEVE_FUZZ_TARGETS bin label pcd ply las ptx xyz pcap pcapng poses toml_preset toml_config map_folder checkpoint)
foreach(target ${SIEVE_FUZZ_TARGETS})
  add_executable(fuzz_${target} fuzz_reader.cpp)
  target_compile_definitions(fuzz_${target} PRIVATE SIEVE_FUZZ_TARGET="${target}")
  target_link_libraries(fuzz_${target} PRIVATE sieve_lib)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
