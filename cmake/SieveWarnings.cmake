# Warnings every Sieve target compiles with; errors in the test and CI builds (SIEVE_WERROR).
function(sieve_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor)
  if(SIEVE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
