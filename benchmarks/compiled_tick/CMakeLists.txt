cmake_minimum_required(VERSION 3.22)
project(jumper_cxx CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")   # -O2, no -march=native (ABI: same alignment as the wheel)
find_package(Python 3.11 EXACT REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
find_package(pinocchio 4.1.0 EXACT CONFIG REQUIRED)   # from site-packages/cmeel.prefix
pybind11_add_module(jumper_cxx MODULE NO_EXTRAS jumper_cxx.cpp)   # NO_EXTRAS: no -flto, no strip
# pinocchio_parsers (URDF) brings pinocchio_default (explicit instantiations) and headers
target_link_libraries(jumper_cxx PRIVATE pinocchio::pinocchio_parsers)
# ProxSuite is header-only; its CMake target wants cereal (not shipped): use the include dir only
target_include_directories(jumper_cxx PRIVATE ${CMEEL_PREFIX}/include)
set_target_properties(jumper_cxx PROPERTIES BUILD_RPATH "${CMEEL_PREFIX}/lib" INSTALL_RPATH "${CMEEL_PREFIX}/lib")
