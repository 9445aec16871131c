#pragma once
// cellpath.v1.CellService: the cells under the server's cells root.

#include <grpcpp/grpcpp.h>

#include "cellpath/v1/cell_service.grpc.pb.h"
#include "server/auth.h"
#include "server/cell_cache.h"

namespace cellpath::server {

class CellServiceImpl final : public v1::CellService::Service {
 public:
  /// `authenticator` (auth.h) checks every call; it outlives the service.
  CellServiceImpl(CellCache* cells, const Authenticator* authenticator)
      : cells_(cells), authenticator_(authenticator) {}

  grpc::Status ListCells(grpc::ServerContext* context, const v1::ListCellsRequest* request,
                         v1::ListCellsResponse* response) override;
  grpc::Status GetCell(grpc::ServerContext* context, const v1::GetCellRequest* request,
                       v1::GetCellResponse* response) override;

 private:
  CellCache* cells_;
  const Authenticator* authenticator_;
};

}  // namespace cellpath::server
