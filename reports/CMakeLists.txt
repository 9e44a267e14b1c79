# Reports: statistics, the paper's tables, figures (gnuplot), report.md.
msp_layer(reports msp::experiments)

# The paper's numbers live in one committed data file that the report compiles
# in and the results pages read (Note [the paper's numbers] in report.cpp).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/paper-numbers.json")
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/paper-numbers.json" MSP_PAPER_NUMBERS_JSON)
configure_file(paper_numbers_json.h.in "${CMAKE_CURRENT_BINARY_DIR}/generated/reports/paper_numbers_json.h" @ONLY)
target_include_directories(msp_reports PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/generated")
