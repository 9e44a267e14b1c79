msp_layer(autograd Eigen3::Eigen SuiteSparse::CHOLMOD SuiteSparse::UMFPACK)
