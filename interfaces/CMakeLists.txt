cmake_minimum_required(VERSION 3.8)
project(seating_planner_interfaces)

if(CMAKE_COMPILER_IS_GNUCXX OR CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_compile_options(-Wall -Wextra -Wpedantic)
endif()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(action_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Fixel.msg"
  "msg/FixelArray.msg"
  "msg/ImpulseSet.msg"
  "msg/PushPoint.msg"
  "msg/SeatingPlan.msg"
  "srv/PlanSeating.srv"
  "action/PlanVerifiedPushes.action"
  DEPENDENCIES action_msgs geometry_msgs std_msgs
)

ament_export_dependencies(rosidl_default_runtime)

ament_package()
