// Mass-weighted k-means of the material, clusters' masses, centroids and contours.
#include "granular/perception/clustering.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "granular/common/errors.hpp"

namespace granular::perception {
namespace {

int choose_cluster_count(const MassMap& mass_map, const Segmentation& segmentation,
                         const ClusteringOptions& options) {
  cv::Mat labels;
  const int n = cv::connectedComponents(segmentation.material_mask, labels, 8, CV_32S);
  std::vector<double> mass(static_cast<size_t>(n), 0.0);
  for (int r = 0; r < labels.rows; ++r) {
    const int* l = labels.ptr<int>(r);
    const float* m = mass_map.mass_mg.ptr<float>(r);
    for (int c = 0; c < labels.cols; ++c) {
      if (l[c] > 0) mass[static_cast<size_t>(l[c])] += static_cast<double>(m[c]);
    }
  }
  int patches = 0;
  for (int i = 1; i < n; ++i) {
    if (mass[static_cast<size_t>(i)] >= options.min_patch_mass_fraction * mass_map.total_mass_mg)
      ++patches;
  }
  return std::clamp(patches, 1, options.max_clusters);
}

}  // namespace

Clustering cluster_material(const MassMap& mass_map, const Segmentation& segmentation,
                            const Calibration& calibration, const ClusteringOptions& options) {
  if (options.clusters < 0 || options.max_clusters < 1 || options.samples < 1 ||
      options.attempts < 1) {
    throw UsageError("clustering: clusters >= 0, max_clusters >= 1, samples >= 1, attempts >= 1");
  }
  Clustering out;
  out.mass_centroid_mm = {0.0, 0.0};
  if (mass_map.mass_mg.empty() || mass_map.total_mass_mg <= 0.0) return out;

  const cv::Rect roi = cv::boundingRect(segmentation.material_mask);
  // Mass centroid and systematic resampling: sample i stands at cumulative mass (i + 0.5) * step.
  double total = 0.0, su = 0.0, sv = 0.0;
  for (int r = roi.y; r < roi.y + roi.height; ++r) {
    const float* m = mass_map.mass_mg.ptr<float>(r);
    for (int c = roi.x; c < roi.x + roi.width; ++c) {
      const double w = m[c];
      total += w;
      su += w * c;
      sv += w * r;
    }
  }
  out.mass_centroid_mm = calibration.to_mm({su / total, sv / total});

  const int n_samples = options.samples;
  cv::Mat samples(n_samples, 2, CV_32F);
  {
    const double step = total / n_samples;
    double cumulative = 0.0;
    int i = 0;
    for (int r = roi.y; r < roi.y + roi.height && i < n_samples; ++r) {
      const float* m = mass_map.mass_mg.ptr<float>(r);
      for (int c = roi.x; c < roi.x + roi.width && i < n_samples; ++c) {
        cumulative += static_cast<double>(m[c]);
        while (i < n_samples && cumulative > (i + 0.5) * step) {
          samples.at<float>(i, 0) = static_cast<float>(c);
          samples.at<float>(i, 1) = static_cast<float>(r);
          ++i;
        }
      }
    }
    for (; i < n_samples; ++i) samples.row(i - 1).copyTo(samples.row(i));  // rounding leftovers
  }

  const int k =
      std::min(options.clusters > 0 ? options.clusters
                                    : choose_cluster_count(mass_map, segmentation, options),
               n_samples);
  cv::Mat labels, centres;
  cv::theRNG().state = options.seed;
  cv::kmeans(samples, k, labels,
             cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 0.05),
             options.attempts, cv::KMEANS_PP_CENTERS, centres);

  // Every material pixel joins its nearest centre.
  std::vector<double> mass(static_cast<size_t>(k), 0.0), cu(mass), cvv(mass);
  cv::Mat label_image(roi.size(), CV_8U, cv::Scalar(255));
  for (int r = roi.y; r < roi.y + roi.height; ++r) {
    const float* m = mass_map.mass_mg.ptr<float>(r);
    auto* l = label_image.ptr<unsigned char>(r - roi.y);
    for (int c = roi.x; c < roi.x + roi.width; ++c) {
      if (m[c] <= 0.0F) continue;
      int best = 0;
      float best_d = 0.0F;
      for (int j = 0; j < k; ++j) {
        const float du = static_cast<float>(c) - centres.at<float>(j, 0);
        const float dv = static_cast<float>(r) - centres.at<float>(j, 1);
        const float d = du * du + dv * dv;
        if (j == 0 || d < best_d) {
          best = j;
          best_d = d;
        }
      }
      l[c - roi.x] = static_cast<unsigned char>(best);
      const auto b = static_cast<size_t>(best);
      const double w = m[c];
      mass[b] += w;
      cu[b] += w * c;
      cvv[b] += w * r;
    }
  }
  for (int j = 0; j < k; ++j) {
    const auto b = static_cast<size_t>(j);
    if (mass[b] <= 0.0) continue;
    Cluster cluster;
    cluster.mass_mg = mass[b];
    cluster.centroid_mm = calibration.to_mm({cu[b] / mass[b], cvv[b] / mass[b]});
    cv::Mat mask = label_image == j;
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE, roi.tl());
    if (!contours.empty()) {
      const auto largest = std::max_element(
          contours.begin(), contours.end(),
          [](const auto& a, const auto& b2) { return cv::contourArea(a) < cv::contourArea(b2); });
      std::vector<cv::Point> simplified;
      cv::approxPolyDP(*largest, simplified, 1.0, true);
      for (const auto& p : simplified)
        cluster.contour_mm.push_back(calibration.to_mm(cv::Point2d(p)));
    }
    out.clusters.push_back(std::move(cluster));
  }
  std::sort(out.clusters.begin(), out.clusters.end(),
            [](const Cluster& a, const Cluster& b) { return a.mass_mg > b.mass_mg; });
  return out;
}

}  // namespace granular::perception
