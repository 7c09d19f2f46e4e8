# vgmctl: the planners' and scientists' command line to vgm-groundd.
add_executable(vgmctl src/main.cc)
target_include_directories(vgmctl PRIVATE include)
target_link_libraries(vgmctl PRIVATE vgm::plan vgm::proto vgm::rpc CLI11::CLI11)
vgm_add_warnings(vgmctl)

# vgm-review: the desktop review client (Qt 6 Widgets); its drawing also makes the offscreen
# review sheet. Only the geometry layer of the core (the ellipse of a covariance).
find_package(Qt6 REQUIRED COMPONENTS Core Gui Widgets)
add_library(vgm_review
  review/src/ground_api.cc
  review/src/image_view.cc
  review/src/main_window.cc
  review/src/render.cc
  review/src/review_data.cc
  review/include/vgm/review/image_view.h
  review/include/vgm/review/main_window.h
)
add_library(vgm::review ALIAS vgm_review)
set_target_properties(vgm_review PROPERTIES AUTOMOC ON)
target_include_directories(vgm_review PUBLIC review/include)
target_link_libraries(vgm_review PUBLIC vgm::plan vgm::proto vgm::geometry Qt6::Widgets Qt6::Gui Qt6::Core)
vgm_add_warnings(vgm_review)

add_executable(vgm-review review/src/review_main.cc)
target_include_directories(vgm-review PRIVATE include)
target_link_libraries(vgm-review PRIVATE vgm::review vgm::rpc CLI11::CLI11)
vgm_add_warnings(vgm-review)
