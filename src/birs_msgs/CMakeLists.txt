cmake_minimum_required(VERSION 3.0.2)
project(birs_msgs)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs nav_msgs actionlib_msgs)

add_message_files(FILES
  Room.msg Door.msg SemanticStep.msg SemanticMap.msg Equipment.msg UwbRange.msg
  MapChange.msg Weights.msg Passage.msg LocalizationStatus.msg RoomCoverage.msg RoomVisit.msg Mission.msg
  RobotStatus.msg Fleet.msg CampaignRoom.msg Campaign.msg Transition.msg StoreyChange.msg LiftRequest.msg)
add_service_files(FILES
  PlanSemanticPath.srv GetBuilding.srv GetWeights.srv SetWeights.srv SetRoomAttributes.srv
  RegisterEquipment.srv MarkVisited.srv GetMapChanges.srv SetMapChanges.srv SaveMap.srv StartSurvey.srv Screenshot.srv Teleport.srv
  Export.srv GetRoomCoverage.srv RecordMission.srv ReservePassage.srv RecordCampaign.srv PlanCampaign.srv SetStorey.srv RideLift.srv)
add_action_files(FILES NavigateToRoom.action ScanCampaign.action)
generate_messages(DEPENDENCIES std_msgs geometry_msgs nav_msgs actionlib_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs geometry_msgs nav_msgs actionlib_msgs)
