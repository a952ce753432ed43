add_library(lbdem_io STATIC atomic_file.cpp vtk_writers.cpp series.cpp checkpoint.cpp)
target_link_libraries(lbdem_io PUBLIC lbdem_options PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::CommonMisc VTK::IOXML HDF5::HDF5)
