cmake_minimum_required(VERSION 3.8)
project(tactile_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Biotac.msg"
  "msg/BiotacAll.msg"
  "msg/ExplorationTrial.msg"
  "msg/TextureDescriptor.msg"
  "msg/TextureRecognition.msg"
  "srv/AddSample.srv"
  "srv/Classify.srv"
  "srv/Explore.srv"
  "srv/GetStatus.srv"
  "srv/LoadModels.srv"
  "srv/ResetTask.srv"
  "srv/SaveModels.srv"
  "srv/TrainPriors.srv"
  "action/ExploreObject.action"
  "action/FitPriors.action"
  "action/RecognizeObject.action"
  DEPENDENCIES std_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
