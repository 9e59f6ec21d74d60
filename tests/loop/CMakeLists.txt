supervins_test(test_loop
  SOURCES synthetic_descriptors.cpp test_kmeans.cpp test_vocabulary.cpp
  DEPS supervins::loop)
