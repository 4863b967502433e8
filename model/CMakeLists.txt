# Analytic Lagrangian models of the TWIP (thesis Chapter 3), integrators,
# linearization. Eigen only.
add_library(twip_model STATIC
  energy.cc
  lagrange_ad.cc
  lagrange.cc
  linearize.cc
  models.cc
  variational.cc
)
target_include_directories(twip_model PUBLIC ${TWIP_INCLUDES})
target_link_libraries(twip_model PUBLIC Eigen3::Eigen PRIVATE twip_warnings)
