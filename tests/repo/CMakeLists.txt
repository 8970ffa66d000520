# Repository checks: the layering of the libraries and the words of code and docs (README.md,
# "Layout"). Both read the source tree only.
find_program(SSME_REPO_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT SSME_REPO_PYTHON3)
  find_program(SSME_REPO_PYTHON3 python3 REQUIRED)
endif()
add_test(NAME repo_layers
         COMMAND ${SSME_REPO_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.py ${PROJECT_SOURCE_DIR})
add_test(NAME repo_words
         COMMAND ${SSME_REPO_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_words.py ${PROJECT_SOURCE_DIR})
