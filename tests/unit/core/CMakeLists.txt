lbdem_add_test(test_deck SOURCES test_deck.cpp test_geometry.cpp LIBS lbdem_scene LABEL unit)
lbdem_add_test(test_bandwidth SOURCES test_bandwidth.cpp LIBS lbdem_core LABEL unit)
lbdem_add_test(test_progress SOURCES test_progress.cpp LIBS lbdem_scene LABEL unit)
