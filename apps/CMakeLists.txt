add_subdirectory(sieve)
