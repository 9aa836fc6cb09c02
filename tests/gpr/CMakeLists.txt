granular_add_gtest(test_gpr_model SOURCES test_gpr_model.cpp LIBS granular::gpr LABELS unit)
granular_add_gtest(test_gpr_sklearn SOURCES test_gpr_sklearn.cpp LIBS granular::gpr LABELS unit)
granular_add_gtest(test_gpr_inverse SOURCES test_gpr_inverse.cpp LIBS granular::gpr LABELS unit)
granular_add_gtest(test_gpr_halton SOURCES test_gpr_halton.cpp LIBS granular::gpr LABELS unit)
# Runs the `granular` binary.
granular_add_gtest(test_gpr_cli SOURCES test_gpr_cli.cpp LIBS granular::gpr LABELS integration)
add_dependencies(test_gpr_cli granular)
granular_add_gtest(test_gpr_transfer SOURCES test_gpr_transfer.cpp LIBS granular::gpr LABELS unit)
