msp_layer(autograd Eigen3::Eigen EXCLUDE sparse_solve.cpp)

# Note [sparse solve component]: the differentiable sparse solve
# (autograd::sparse_solve, declared in autograd/sparse.h) is the only code
# that needs SuiteSparse, so it is a component of its own, msp::sparse_solve:
# a program that never solves a sparse system (a dense MLP) links no
# SuiteSparse library. Calling sparse_solve without linking it is an
# undefined reference to autograd::sparse_solve.
add_library(msp_sparse_solve STATIC sparse_solve.cpp)
target_link_libraries(msp_sparse_solve PUBLIC msp_autograd SuiteSparse::CHOLMOD SuiteSparse::UMFPACK)
target_compile_features(msp_sparse_solve PUBLIC cxx_std_20)
set_target_properties(msp_sparse_solve PROPERTIES EXPORT_NAME sparse_solve)
add_library(msp::sparse_solve ALIAS msp_sparse_solve)
install(TARGETS msp_sparse_solve EXPORT msp-sparse_solve-targets ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}"
        COMPONENT dev LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}" COMPONENT dev)
install(EXPORT msp-sparse_solve-targets NAMESPACE msp:: DESTINATION "${CMAKE_INSTALL_LIBDIR}/cmake/msp"
        COMPONENT dev)
