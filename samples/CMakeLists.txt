# The generator of the example deep files kept in samples/ (not installed).
add_executable(deep_make_samples generate/main.cpp)
target_link_libraries(deep_make_samples PRIVATE deep::deep)
