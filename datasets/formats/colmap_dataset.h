// A COLMAP project folder as multi-view data, without `nrlab colmap`: the layout COLMAP's
// image_undistorter writes and 3DGS's convert.py leaves (images/ and sparse/ or sparse/N/ with
// pinhole cameras), read straight into the framework's cameras.
#pragma once

#include <filesystem>
#include <string>

#include "datasets/formats/blender_dataset.h"

namespace nrlab::datasets {

/// Whether `root` holds images/ and a COLMAP model in sparse/ or sparse/N/.
bool is_colmap_folder(const std::filesystem::path& root);

/// One split of a COLMAP folder: the largest model under sparse/ (a split reconstruction
/// leaves several), images from images/, poses normalized as `nrlab colmap` normalizes them
/// (normalize_scene), every 8th image in name order is the "test" and "val" split (the LLFF /
/// mip-NeRF 360 convention), the others "train"; "all" is every image. InputError naming the
/// file for a model with distorted cameras (undistort first: `nrlab colmap` or
/// `colmap image_undistorter`), a missing image, and everything read_colmap_model() rejects.
MultiViewSplit load_colmap_split(const std::filesystem::path& root, const std::string& split,
                                 const LoadOptions& options = {});

}  // namespace nrlab::datasets
