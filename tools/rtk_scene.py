"""A gjp scene in RTK's types, shared by tools/rtk_joseph.py and
tools/rtk_reconstruct.py.

gjp's conventions (docs/conventions.md): volumes are raw float32, x fastest;
a grid is its shape, spacing and the offset of its centre (mm); views are
cone_vec rows (source, detector centre, u, v in mm). RTK's
ThreeDCircularProjectionGeometry takes each view in its vector form
AddProjection(source, detector position, row vector, column vector); the
projection image's x axis runs along u (columns), its y axis along v (rows),
with spacing |u|, |v| and origin -(n-1)/2 pixels, so pixel (row, col) of the
RTK stack lies where gjp puts it. A volume's ITK origin is the centre of its
voxel (0, 0, 0).
"""
import numpy as np


def triple(text, kind=float):
    v = [kind(x) for x in text.split(",")]
    if len(v) == 1:
        v = v * 3
    if len(v) != 3:
        raise SystemExit(f"expected 3 comma-separated values, got '{text}'")
    return v


def add_scene_arguments(ap):
    ap.add_argument("--shape", required=True, help="Nx,Ny,Nz")
    ap.add_argument("--spacing", default="1", help="sx,sy,sz mm")
    ap.add_argument("--offset", default="0", help="centre of the grid, mm")
    ap.add_argument("--geometry", required=True, help="cone_vec rows, 12 numbers per line")
    ap.add_argument("--detector", required=True, help="rows,cols")
    ap.add_argument("--threads", type=int, default=2)


def set_threads(itk, threads):
    itk.MultiThreaderBase.SetGlobalMaximumNumberOfThreads(threads)
    itk.MultiThreaderBase.SetGlobalDefaultNumberOfThreads(threads)


class RtkScene:
    def __init__(self, itk, rtk, a):
        self.itk, self.rtk = itk, rtk
        self.shape = triple(a.shape, int)
        self.spacing = triple(a.spacing)
        self.offset = triple(a.offset)
        self.rows, self.cols = [int(x) for x in a.detector.split(",")]
        views = np.loadtxt(a.geometry, comments="#", ndmin=2)
        if views.shape[1] != 12:
            raise SystemExit(f"{a.geometry}: expected 12 numbers per line")
        self.n_views = len(views)
        self.du = np.linalg.norm(views[0, 6:9])
        self.dv = np.linalg.norm(views[0, 9:12])
        self.geometry = rtk.ThreeDCircularProjectionGeometry.New()
        for g in views:
            if abs(np.linalg.norm(g[6:9]) - self.du) > 1e-9 * self.du or \
               abs(np.linalg.norm(g[9:12]) - self.dv) > 1e-9 * self.dv:
                raise SystemExit("RTK's projection stack has one pixel size: all views need the same |u|, |v|")
            ok = self.geometry.AddProjection(itk.Point[itk.D, 3](list(g[0:3])), itk.Point[itk.D, 3](list(g[3:6])),
                                             itk.Vector[itk.D, 3](list(g[6:9] / self.du)),
                                             itk.Vector[itk.D, 3](list(g[9:12] / self.dv)))
            if not ok:
                raise SystemExit("RTK refused a view of the geometry")
        self.image_type = itk.Image[itk.F, 3]
        self._sources = []

    def volume_origin(self):
        return [self.offset[k] - 0.5 * (self.shape[k] - 1) * self.spacing[k] for k in range(3)]

    def volume(self, path):
        """The volume file as an ITK image on the scene's grid."""
        data = np.fromfile(path, dtype=np.float32)
        if data.size != self.shape[0] * self.shape[1] * self.shape[2]:
            raise SystemExit(f"{path}: {data.size} floats, expected {self.shape}")
        image = self.itk.image_from_array(data.reshape(self.shape[2], self.shape[1], self.shape[0]))  # [z][y][x]
        image.SetSpacing(self.spacing)
        image.SetOrigin(self.volume_origin())
        return image

    def empty_volume(self):
        """A zero volume on the scene's grid (RTK's starting image)."""
        source = self.rtk.ConstantImageSource[self.image_type].New()
        source.SetOrigin(self.volume_origin())
        source.SetSpacing(self.spacing)
        source.SetSize(self.shape)
        source.SetConstant(0.0)
        self._sources.append(source)  # an output's pipeline dies with its source
        return source.GetOutput()

    def empty_projections(self):
        source = self.rtk.ConstantImageSource[self.image_type].New()
        source.SetOrigin([-0.5 * (self.cols - 1) * self.du, -0.5 * (self.rows - 1) * self.dv, 0.0])
        source.SetSpacing([self.du, self.dv, 1.0])
        source.SetSize([self.cols, self.rows, self.n_views])
        source.SetConstant(0.0)
        self._sources.append(source)
        return source.GetOutput()

    def projections(self, path):
        """A gjp projection file (views, rows, cols) as RTK's stack."""
        data = np.fromfile(path, dtype=np.float32)
        if data.size != self.n_views * self.rows * self.cols:
            raise SystemExit(f"{path}: {data.size} floats, expected {self.n_views}x{self.rows}x{self.cols}")
        image = self.itk.image_from_array(data.reshape(self.n_views, self.rows, self.cols))
        image.SetSpacing([self.du, self.dv, 1.0])
        image.SetOrigin([-0.5 * (self.cols - 1) * self.du, -0.5 * (self.rows - 1) * self.dv, 0.0])
        return image
