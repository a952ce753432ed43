# Fluid unit tests: lattice identities, kernel moments, boundary recipes, the solver against a
# two-lattice reference.
lbdem_add_test(test_fluid_lattice SOURCES test_lattice.cpp LIBS lbdem_options LABEL unit)
lbdem_add_test(test_fluid_kernels SOURCES test_kernels.cpp LIBS lbdem_options LABEL unit)
lbdem_add_test(test_fluid_boundary SOURCES test_boundary.cpp LIBS lbdem_options LABEL unit)
lbdem_add_test(test_fluid_solver SOURCES test_solver.cpp LIBS lbdem_fluid LABEL unit)
