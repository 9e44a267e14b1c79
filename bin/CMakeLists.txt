file(GLOB _src CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_executable(msp ${_src})
target_link_libraries(msp PRIVATE msp::reports msp::experiments msp::selfplay msp::nn msp::autograd msp::envs msp::io
                      CLI11::CLI11 fmt::fmt tomlplusplus::tomlplusplus)
set_target_properties(msp PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
target_compile_definitions(msp PRIVATE MSP_VERSION="${PROJECT_VERSION}")
install(TARGETS msp RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}" COMPONENT cli)
