// Reads an XDMF file with the Xdmf3 library, the one ParaView's Xdmf3 readers are built on, and
// prints per grid of the first temporal collection: "grid K TIME POINTS CELLS X0 Y0 Z0 XL YL ZL"
// (the first and last point), then "attr K NAME SIZE" per attribute. Exit 1 with the library's
// message on an error. Built only where Debian's libxdmf-dev is installed (CMakeLists.txt).
#include <XdmfAttribute.hpp>
#include <XdmfDomain.hpp>
#include <XdmfGeometry.hpp>
#include <XdmfGridCollection.hpp>
#include <XdmfReader.hpp>
#include <XdmfTime.hpp>
#include <XdmfTopology.hpp>
#include <XdmfUnstructuredGrid.hpp>

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  try {
    shared_ptr<XdmfDomain> d = shared_dynamic_cast<XdmfDomain>(XdmfReader::New()->read(argv[1]));
    if (!d || d->getNumberGridCollections() < 1) {
      std::printf("no temporal collection\n");
      return 1;
    }
    shared_ptr<XdmfGridCollection> c = d->getGridCollection(0);
    for (unsigned k = 0; k < c->getNumberUnstructuredGrids(); ++k) {
      shared_ptr<XdmfUnstructuredGrid> g = c->getUnstructuredGrid(k);
      shared_ptr<XdmfGeometry> geo = g->getGeometry();
      geo->read();
      shared_ptr<XdmfTopology> top = g->getTopology();
      top->read();
      const unsigned n = geo->getNumberPoints();
      std::printf("grid %u %.17g %u %u", k, g->getTime() ? g->getTime()->getValue() : -1.0, n, top->getNumberElements());
      for (unsigned i : {0u, n ? n - 1 : 0u})
        for (unsigned a = 0; a < 3; ++a) std::printf(" %.17g", n ? geo->getValue<double>(3 * i + a) : 0.0);
      std::printf("\n");
      for (unsigned a = 0; a < g->getNumberAttributes(); ++a) {
        shared_ptr<XdmfAttribute> at = g->getAttribute(a);
        at->read();
        std::printf("attr %u %s %u\n", k, at->getName().c_str(), at->getSize());
      }
    }
  } catch (const std::exception& e) {
    std::printf("error: %s\n", e.what());
    return 1;
  }
  return 0;
}
