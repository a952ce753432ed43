# tests for validation/dem (added by the module owner)
lbdem_add_test(test_dem_two_body SOURCES test_dem_two_body.cpp LIBS lbdem_dem lbdem_scene
               LABEL validation TIMEOUT 300)
target_compile_definitions(test_dem_two_body PRIVATE LBDEM_INPUTS_DIR="${PROJECT_SOURCE_DIR}/inputs")
lbdem_add_test(test_dem_box SOURCES test_dem_box.cpp LIBS lbdem_dem lbdem_scene
               LABEL validation TIMEOUT 600)
target_compile_definitions(test_dem_box PRIVATE LBDEM_INPUTS_DIR="${PROJECT_SOURCE_DIR}/inputs")
lbdem_add_test(test_dem_injection SOURCES test_injection.cpp LIBS lbdem_dem lbdem_scene
               LABEL validation TIMEOUT 300)
lbdem_add_test(test_dem_threads SOURCES test_dem_threads.cpp LIBS lbdem_dem lbdem_scene
               LABEL validation TIMEOUT 300)
target_compile_definitions(test_dem_threads PRIVATE LBDEM_INPUTS_DIR="${PROJECT_SOURCE_DIR}/inputs")
lbdem_add_test(test_dem_multirate SOURCES test_multirate.cpp LIBS lbdem_dem lbdem_scene
               LABEL validation TIMEOUT 600)
lbdem_add_test(test_dem_contact_events SOURCES test_contact_events.cpp LIBS lbdem_dem lbdem_scene
               LABEL validation TIMEOUT 600)
target_compile_definitions(test_dem_contact_events PRIVATE LBDEM_INPUTS_DIR="${PROJECT_SOURCE_DIR}/inputs")
lbdem_add_test(test_dem_islands SOURCES test_islands.cpp LIBS lbdem_dem lbdem_scene
               LABEL validation TIMEOUT 300)
