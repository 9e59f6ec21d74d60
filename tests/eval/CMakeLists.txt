supervins_test(test_eval
  SOURCES test_association.cpp test_alignment.cpp test_alignment_uncertainty.cpp test_eval_command_bounds.cpp
          test_metrics.cpp test_reference_agreement.cpp test_report.cpp test_two_view_ruler.cpp test_comparison.cpp
          test_page_checks.cpp
  DEPS supervins::eval)
# test_two_view_ruler runs `supervins pair-ruler`.
add_dependencies(test_eval supervins)
