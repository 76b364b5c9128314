# ROS layer: messages, the forecast node, the scripted observer and the rostests. Included from CMakeLists.txt
# when catkin is found, before the core and I/O targets exist: the targets that link them are declared at the
# end of the top-level CMakeLists.txt (cmake_language(DEFER), CMake >= 3.19), once LAVA_HAVE_IO is known.

find_package(catkin REQUIRED COMPONENTS roscpp roslib message_generation std_msgs geometry_msgs nav_msgs sensor_msgs
             visualization_msgs std_srvs tf2_ros message_filters diagnostic_updater actionlib actionlib_msgs dynamic_reconfigure)

add_message_files(DIRECTORY msg FILES TerrainMap.msg VentObservation.msg FlowForecast.msg)
add_service_files(DIRECTORY srv FILES LoadTerrain.srv LoadState.srv)
add_action_files(DIRECTORY action FILES RunForecast.action)
generate_messages(DEPENDENCIES std_msgs geometry_msgs nav_msgs actionlib_msgs)
# The node's live settings: ForecastConfig.h and the Python ForecastConfig (before catkin_package).
generate_dynamic_reconfigure_options(cfg/Forecast.cfg)

catkin_package(
  INCLUDE_DIRS include
  CATKIN_DEPENDS roscpp roslib message_runtime std_msgs geometry_msgs nav_msgs sensor_msgs visualization_msgs std_srvs
                 tf2_ros message_filters diagnostic_updater actionlib actionlib_msgs dynamic_reconfigure)

catkin_install_python(PROGRAMS scripts/vent_observer.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

function(_lava_ros_targets)
  if(NOT LAVA_HAVE_IO)
    message(WARNING "lava_forecast: GDAL/yaml-cpp not found: the ROS node (it loads its DEM through GDAL) is not built")
    return()
  endif()
  add_library(lava_ros STATIC src/ros/ros_conversions.cpp src/ros/forecast_markers.cpp src/ros/terrain_frames.cpp)
  target_include_directories(lava_ros PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/src/ros
                             ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_INCLUDE_DESTINATION})
  target_include_directories(lava_ros SYSTEM PUBLIC ${catkin_INCLUDE_DIRS})
  target_link_libraries(lava_ros PUBLIC lava_io ${catkin_LIBRARIES})  # lava_io: CRSs of maps and vents
  target_compile_options(lava_ros PRIVATE -Wall -Wextra)
  add_dependencies(lava_ros ${PROJECT_NAME}_generate_messages_cpp)

  add_executable(forecast_node src/ros/forecast_node.cpp src/ros/node_terrain.cpp src/ros/node_publish.cpp
                 src/ros/node_state.cpp src/ros/node_action.cpp src/ros/node_reconfigure.cpp src/ros/node_params.cpp
                 src/ros/node_status.cpp src/ros/forecast_outputs.cpp)
  target_link_libraries(forecast_node PRIVATE lava_ros lava_io lava_formats ${catkin_LIBRARIES})
  target_compile_options(forecast_node PRIVATE -Wall -Wextra)
  # grid_map_msgs is not packaged by Debian: the terrain_grid_map subscription is built only where it is found.
  # Its conversion (core/grid_map_layout.hpp, src/ros/grid_map_conversion.hpp) is built and tested everywhere.
  find_package(grid_map_msgs QUIET)
  if(grid_map_msgs_FOUND)
    target_include_directories(forecast_node SYSTEM PRIVATE ${grid_map_msgs_INCLUDE_DIRS})
    target_compile_definitions(forecast_node PRIVATE LAVA_HAVE_GRID_MAP_MSGS=1)
    message(STATUS "lava_forecast: grid_map_msgs found: the node subscribes to terrain_grid_map")
  else()
    message(STATUS "lava_forecast: grid_map_msgs not found: no terrain_grid_map subscription")
  endif()
  add_dependencies(forecast_node ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)

  # The install space: `catkin_make install` (or `cmake --install`) gives a package rosrun and roslaunch find
  # from its setup.bash alone, with the default DEM, scenes, launch files and rviz view in its share folder.
  install(TARGETS forecast_node lava_sim RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(DIRECTORY launch config data msg srv action cfg DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

  foreach(t terrain_msg vent_msg cloud_msg)  # the ROS message decoders; the others are in CMakeLists.txt
    lava_add_fuzz_target(${t} lava_ros)
  endforeach()

  if(TARGET GTest::gtest_main)
    add_executable(lava_ros_tests test/ros/test_ros_conversions.cpp test/ros/test_georef_conversions.cpp
                   test/ros/test_cloud_conversions.cpp test/ros/test_grid_map_conversion.cpp
                   test/ros/test_forecast_markers.cpp test/ros/test_node_params.cpp test/ros/test_terrain_frames.cpp
                   src/ros/node_params.cpp)
    target_link_libraries(lava_ros_tests PRIVATE lava_ros lava_io GTest::gtest_main)
    target_compile_definitions(lava_ros_tests PRIVATE LAVA_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    gtest_discover_tests(lava_ros_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS rosconv)
  endif()

  if(CATKIN_ENABLE_TESTING)
    find_package(rostest REQUIRED)
    file(GLOB _lava_rostests RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS test/ros/*.test)
    foreach(t ${_lava_rostests})
      add_rostest(${t} DEPENDENCIES forecast_node ${PROJECT_NAME}_generate_messages_py)
      string(REPLACE "/" "_" _name ${t})
      # ctest runs them (catkin registers each as _ctest_<pkg>_rostest_<name>); label them so that
      # scripts/test can run them after the gtest suites, one at a time.
      set_tests_properties(_ctest_${PROJECT_NAME}_rostest_${_name} PROPERTIES LABELS ros TIMEOUT 300 RUN_SERIAL ON)
    endforeach()
    # The README's rosrun and roslaunch lines, as a user types them after the README's build.
    add_test(NAME readme_commands COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/test_readme_commands.sh
             ${CATKIN_DEVEL_PREFIX})
    set_tests_properties(readme_commands PROPERTIES LABELS ros TIMEOUT 300 RUN_SERIAL ON)
    # The install space, installed into a temporary prefix: rosrun finds the node and the node its DEM there.
    add_test(NAME install_space COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/test_install_space.sh
             ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(install_space PROPERTIES LABELS ros TIMEOUT 300 RUN_SERIAL ON)
  endif()
endfunction()

if(CMAKE_VERSION VERSION_LESS 3.19)
  message(WARNING "lava_forecast: CMake >= 3.19 is needed to build the ROS node; only the messages are built")
else()
  cmake_language(DEFER DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR} CALL _lava_ros_targets)
endif()
