# Benchmarks: built only on request (EXCLUDE_FROM_ALL), e.g.
#   cmake --build build --target wetpack_bench_tess && benchmarks/tessellation_bench.sh build
add_executable(wetpack_bench_tess EXCLUDE_FROM_ALL tessellation_bench.cpp)
target_link_libraries(wetpack_bench_tess PRIVATE wetpack_all)
target_compile_options(wetpack_bench_tess PRIVATE ${WETPACK_WARNINGS})
