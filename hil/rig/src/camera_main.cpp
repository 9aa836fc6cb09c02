// granular-rig-camera: the rig's camera process. Asks the world for an image every period
// and writes it as a PNG frame into the camera folder, which the host reads as its camera
// (host/perception's FileCamera on a folder: the newest *.png).
#include <CLI/CLI.hpp>

#include <opencv2/core.hpp>

#include "granular/rig/camera_folder.hpp"
#include "granular/rig/endpoints.hpp"
#include "granular/rig/world_link.hpp"
#include "process_main.hpp"

int main(int argc, char** argv) {
  using namespace granular;
  return rig::detail::run_process("granular-rig-camera", [&] {
    CLI::App app{"granular-rig-camera: the HIL rig's camera (started by granular rig up)"};
    std::string link_path, ready_path, dir;
    double period_s = 0.5;
    app.add_option("--link", link_path, "Physics link file of the world")->required();
    app.add_option("--ready-file", ready_path, "Written once the first frame is written")
        ->required();
    app.add_option("--dir", dir, "Folder for the PNG frames")->required();
    app.add_option("--period-s", period_s, "Seconds between frames")->check(CLI::Range(0.02, 60.0));
    CLI11_PARSE(app, argc, argv);
    rig::detail::install_stop_signals();

    SteadyClock clock;
    auto link = rig::WorldLink::open(link_path, clock);
    rig::CameraFolderWriter writer(dir);
    std::vector<std::uint8_t> bytes;
    // Requests a frame and writes it once the world has rendered it.
    std::uint64_t pending = 0;
    auto poll = [&] {
      int w = 0, h = 0;
      if (pending == 0 || !link.read_image(pending, bytes, w, h)) return false;
      const cv::Mat img(h, w, CV_8UC3, bytes.data());
      writer.write(img);
      pending = 0;
      return true;
    };
    pending = link.request_frame();
    const auto deadline = clock.now() + std::chrono::seconds(10);
    while (!poll()) {
      if (clock.now() > deadline) throw std::runtime_error("the world renders no camera image");
      clock.sleep_for(std::chrono::milliseconds(2));
    }
    clock.schedule_periodic(
        "camera.request", Nanoseconds{static_cast<std::int64_t>(period_s * 1e9)}, [&](Nanoseconds) {
          if (pending == 0) pending = link.request_frame();
        });
    clock.schedule_periodic("camera.poll", std::chrono::milliseconds(5),
                            [&](Nanoseconds) { poll(); });
    rig::write_ready_file(ready_path, {{"dir", dir}});
    std::fprintf(stderr, "camera serving into %s every %.3f s\n", dir.c_str(), period_s);
    rig::detail::serve_until_stopped(clock);
    std::fprintf(stderr, "camera stopping after %llu frames\n",
                 static_cast<unsigned long long>(writer.frames_written()));
    return 0;
  });
}
