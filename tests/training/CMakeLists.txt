# Checks of the Python training code (training/), run with Debian's interpreter: /usr/bin/python3
# with python3-numpy, python3-opencv, python3-torch and python3-yaml (scripts/install_deps.sh).
# test_sim_pairs.py generates a 2 s mono sequence with the built `supervins sim --depth` and checks
# the ground-truth correspondences of simulator frame pairs (a few seconds).
if(EXISTS /usr/bin/python3)
  add_test(NAME training_sim_pairs
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/training/test_sim_pairs.py --supervins $<TARGET_FILE:supervins>)
  set_tests_properties(training_sim_pairs PROPERTIES LABELS training TIMEOUT 180)
  # Round 5's distillation losses and hard augmentations (training/test_distill.py): a student
  # equal to the teacher gives ~0 loss and a perturbed one more, the teacher from ../shared/weights
  # loads (a failure, not a skip, when the file is there), and 4 steps of the trainer with the
  # teacher export the official tensors only. About 15 s.
  add_test(NAME training_distill COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/training/test_distill.py)
  set_tests_properties(training_distill PROPERTIES LABELS training TIMEOUT 180)
endif()
